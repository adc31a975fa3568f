"""`envbake light-texture` and the textured quad: the chain against its definition texel by
texel (tests/naive.py), the furnace (a constant light stays constant at every level, a white
texture shades as the untextured quad), the files and what they say, bad images refused,
and the textured LTC against brute force with the light's own bilinear texture (a fifth of
benchmarks/area_lights.py's lights)."""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import envbake
from envbake.io.dds import read_dds
from envbake.io.images import read_image, write_image
from envbake.io.ktx2 import read_ktx2

import area_cases
import naive
from clients import real_hdri
from conftest import invoke

N = np.array([0.0, 0.0, 1.0])
HEMISPHERE = np.array([[1e5, 1e5, 1], [-1e5, 1e5, 1], [-1e5, -1e5, 1], [1e5, -1e5, 1]], float)


@pytest.mark.parametrize("shape", [(16, 16), (12, 20), (13, 7), (33, 18)])
def test_chain_is_its_definition(shape):
    """Every level against the direct sums; power-of-two multiples exactly (float32), other
    sizes through the interpolated field (module docstring)."""
    rng = np.random.default_rng(sum(shape))
    light = rng.uniform(0, 1, shape + (3,))
    chain = envbake.light_texture(light)
    assert len(chain) == 1 + int(np.log2(max(shape)))
    np.testing.assert_array_equal(chain[0][..., :3], light.astype(np.float32))
    assert np.all(chain[0][..., 3] == 1)
    exact = shape[0] % 16 == 0 or shape[1] % 4 == 0 and shape[0] % 4 == 0
    for k in range(1, len(chain)):
        ref = naive.light_texture_level(light, k)
        assert chain[k].shape == ref.shape == (max(1, shape[0] >> k), max(1, shape[1] >> k), 4)
        np.testing.assert_allclose(chain[k], ref, atol=2e-7 if exact else 1e-4)
        assert ref[..., 3].max() < 1 and ref[..., 3].min() > 0.1      # coverage: the edge shows


def test_a_constant_light_stays_constant_and_white_shades_as_untextured(ltc64):
    """The furnace of the chain: RGB / A of a constant light is that constant at every texel of
    every level; a white light texture makes ltc_textured_shade ltc_shade and
    textured_irradiance polygon_irradiance."""
    chain = envbake.light_texture(np.full((24, 40, 3), [0.25, 1.0, 3.0]))
    for level in chain:
        np.testing.assert_allclose(level[..., :3] / level[..., 3:], np.broadcast_to([0.25, 1.0, 3.0], level[..., :3].shape),
                                   rtol=1e-6)
    white = envbake.light_texture(np.ones((8, 8, 3)))
    for r, NoV, quad in area_cases.quad_cases(20):
        v = area_cases.view(NoV)
        np.testing.assert_allclose(envbake.ltc_textured_shade(ltc64, white, N, v, r, quad),
                                   float(envbake.ltc_shade(ltc64, N, v, r, quad)), rtol=1e-6, atol=1e-12)
        np.testing.assert_allclose(envbake.textured_irradiance(white, N, quad),
                                   envbake.polygon_irradiance(N, quad), rtol=1e-6, atol=1e-12)


def test_the_fetch_follows_the_texture_where_the_lobe_is(ltc64):
    """A near-mirror lobe over the middle of a two-colour light (left red, right green, as the
    texture's u runs from vertex 0 to 1) sees the colour there; turning the quad's corners
    round swaps it."""
    light = np.zeros((16, 32, 3))
    light[:, :16, 0] = 1.0
    light[:, 16:, 1] = 1.0
    chain = envbake.light_texture(light)
    v = area_cases.view(0.8)
    mirror = np.array([-v[0], 0, v[2]]) * 2
    quad = np.array([mirror + [-0.6, -0.4, 0], mirror + [0.6, -0.4, 0], mirror + [0.6, 0.4, 0],
                     mirror + [-0.6, 0.4, 0]]) + [-0.3, 0, 0]        # the mirror point on the right
    rgb = envbake.ltc_textured_shade(ltc64, chain, N, v, 0.1, quad)
    assert rgb[1] > 20 * rgb[0]
    rgb = envbake.ltc_textured_shade(ltc64, chain, N, v, 0.1, quad[[1, 0, 3, 2]])
    assert rgb[0] > 20 * rgb[1]


def _exe():
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    return exe if os.path.exists(exe) else shutil.which("envbake")


def test_command_files_metadata_and_determinism(tmp_path):
    from envbake.render.area_preview import light_pattern
    src = tmp_path / "light.exr"
    write_image(src, light_pattern(48, 16), "float")
    for threads in ("1", "2"):
        r = subprocess.run([_exe(), "--threads", threads, "light-texture", str(src), "-o",
                            str(tmp_path / f"t{threads}.dds")], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    assert (tmp_path / "t1.dds").read_bytes() == (tmp_path / "t2.dds").read_bytes()
    d = read_dds(tmp_path / "t1.dds")
    chain = envbake.light_texture(src)
    assert d.format == "rgba16f" and len(d.levels) == len(chain) == 6
    for level, want in zip(d.levels, chain):
        np.testing.assert_allclose(level[0], want, rtol=2e-3, atol=1e-4)
    side = json.loads((tmp_path / "t1.dds.json").read_text())
    assert "form factor" in side["envbake:filter"] and "2^k" in side["envbake:widths"]
    assert side["envbake:border"].startswith("none") and side["envbake:levels"] == "6"
    assert invoke("light-texture", src, "-o", tmp_path / "t.ktx2", "--levels", 3,
                  "--pixel-format", "rgba32f").exit_code == 0
    k = read_ktx2(tmp_path / "t.ktx2")
    assert k.format == "rgba32f" and len(k.levels) == 3
    assert "form factor" in k.key_values["envbake:filter"] and k.key_values["envbake:levels"] == "3"
    np.testing.assert_array_equal(k.levels[2][0], chain[2])
    # OpenEXR: the whole chain (1 x 1 last), the levels asked for said in the header
    assert invoke("light-texture", src, "-o", tmp_path / "t.exr", "--levels", 3).exit_code == 0
    exr = read_image(tmp_path / "t.exr", all_levels=True)
    assert len(exr.mips[0]) == 6 and exr.mips[0][-1].shape[:2] == (1, 1)
    assert str(exr.attributes["envbake:levels"]) == "3" and "border" in " ".join(exr.attributes)
    np.testing.assert_allclose(exr.mips[0][4], chain[4], rtol=2e-3, atol=1e-4)
    # the default name, and sRGB images decoded
    png = tmp_path / "screen.png"
    write_image(png, np.full((8, 8, 3), 0.5, np.float32), "uint8")
    r = subprocess.run([_exe(), "light-texture", str(png)], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0 and "screen_light.dds" in r.stderr
    level0 = read_dds(tmp_path / "screen_light.dds").levels[0][0]
    assert level0[0, 0, 0] == pytest.approx(((128 / 255 + 0.055) / 1.055) ** 2.4, rel=2e-3)


def test_bad_images_one_line_exit_2_nothing_written(tmp_path):
    light = np.full((8, 8, 3), 0.5, np.float32)
    light[2, 3, 1] = np.nan
    write_image(tmp_path / "nan.exr", light, "float")
    light[2, 3, 1] = -1.0
    write_image(tmp_path / "negative.exr", light, "float")
    (tmp_path / "junk.png").write_bytes(b"not an image")
    for name, words in (("nan.exr", "NaN"), ("negative.exr", "negative"), ("junk.png", "not an image"),
                        ("missing.exr", "no such file")):
        out = tmp_path / "out.dds"
        r = invoke("light-texture", tmp_path / name, "-o", out)
        assert r.exit_code == 2 and words in r.stderr and name in r.stderr, r.stderr
        assert r.stderr.count("\n") == 1 and not out.exists() and not (tmp_path / "out.dds.json").exists()
    r = invoke("light-texture", tmp_path / "nan.exr", "-o", tmp_path / "out.png")
    assert r.exit_code == 2 and ".dds, .ktx2 or .exr" in r.stderr
    r = invoke("light-texture", tmp_path / "negative.exr", "-o", tmp_path / "o.dds", "--levels", 9)
    assert r.exit_code == 2
    with pytest.raises(ValueError, match="NaN"):
        envbake.light_texture(np.full((4, 4, 3), np.nan))
    with pytest.raises(envbake.UsageError, match="1 to 3 levels"):
        envbake.light_texture(np.ones((4, 4, 3)), levels=4)
    quad = np.array([[0, 0, 2], [1, 0, 2], [0, 1, 2], [1, 1, 2.0]])           # crosses itself
    chain = envbake.light_texture(np.ones((4, 4, 3)))
    for bad, words in ((quad, "crosses itself"), (np.array([[0, 0, 2], [1, 0, 2], [0.2, 0.2, 2], [0, 1, 2.0]]),
                                                   "not convex"),
                       (np.array([[0, 0, 2], [1, 0, 2], [1, 1, 2.5], [0, 1, 2.0]]), "not planar"),
                       (np.array([[0, 0, 2], [1, 0, 2], [2, 0, 2], [3, 0, 2.0]]), "degenerate")):
        with pytest.raises(envbake.ShapeError, match=words):
            envbake.textured_irradiance(chain, N, bad)


@pytest.fixture(scope="module")
def textures(tmp_path_factory):
    size = 64
    return {"gradient": area_cases.gradient(size, size),
            "photograph": area_cases.photograph(real_hdri(tmp_path_factory, "city"), size, size),
            "fine text": area_cases.fine_text(size, size)}


def test_textured_quads_against_brute_force(ltc64, textures):
    """A fifth of the 200 rectangles x three textures (64^2): the textured LTC's error, as a
    fraction of the albedo, per roughness band, beside the untextured LTC's on the same lights.
    Within 3x of the untextured error in every band for the gradient, and from roughness 0.33
    up for all three; below it, where the lobe sees the photograph's and the text's detail,
    the bounds are the measured errors with a margin (docs/area-lights.md: the shortfall)."""
    chains = {name: envbake.light_texture(t) for name, t in textures.items()}
    rows = {name: [] for name in textures}
    untextured, albedo = [], {}
    for r, NoV, quad in area_cases.quad_cases()[::5]:
        v = area_cases.view(NoV)
        a = albedo.setdefault((r, NoV), naive.polygon_ggx(N, v, r * r, HEMISPHERE, grid=256))
        plain = naive.polygon_ggx(N, v, r * r, quad, grid=256)
        untextured.append((r, abs(float(envbake.ltc_shade(ltc64, N, v, r, quad)) - plain) / a))
        for name, tex in textures.items():
            ref = naive.textured_quad_ggx(N, v, r * r, quad, tex, grid=256)
            got = envbake.ltc_textured_shade(ltc64, chains[name], N, v, r, quad)
            rows[name].append((r, float(np.abs(got - ref).mean()) / a))
    plain = area_cases.band_means(untextured)
    # measured here: below 0.33, untextured 0.038%, gradient 0.060%, photograph 0.22%, fine
    # text 0.93%; above it, every texture within 1.1x of the untextured error
    detail = {"photograph": 0.004, "fine text": 0.015}
    for name, errors in rows.items():
        bands = area_cases.band_means(errors)
        for band, (error, cases) in bands.items():
            assert cases >= 8
            if band == "0-0.33" and name in detail:
                assert error < detail[name], (name, bands, plain)
            else:
                assert error <= 3 * plain[band][0], (name, band, bands, plain)
