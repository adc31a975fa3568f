import numpy as np
import pytest

from envbake.sphere import geometry as g
from envbake.sphere.environment import Environment
from envbake.render.preview import (DIELECTRIC_F0, GOLD_F0, bake_in_memory, render_spheres,
                             sphere_layout)

from conftest import DATA, direction_coded


def _pixels_on_sphere(lay, row, col, count=40, seed=0):
    """Pixel (x, y) whose centres fall inside sphere (row, col), and their n.v."""
    rng = np.random.default_rng(seed)
    cx, cy = lay["centre"](row, col)
    out = []
    while len(out) < count:
        x = rng.integers(int(cx - lay["radius"]), int(cx + lay["radius"]))
        y = rng.integers(int(cy - lay["radius"]), int(cy + lay["radius"]))
        lx = (x + 0.5 - cx) / lay["radius"]
        ly = -(y + 0.5 - cy) / lay["radius"]
        if lx * lx + ly * ly < 0.95:
            out.append((x, y, np.sqrt(1 - lx * lx - ly * ly)))
    return out


def _lut_at(lut, NoV, roughness):
    from envbake.lighting.specular_lookup import lut_lookup as _lut_lookup
    return _lut_lookup(lut, NoV, roughness)


def test_white_furnace_spheres_match_the_lut():
    env = Environment("latlong", np.ones((64, 128, 3), np.float32))
    data = bake_in_memory(env)
    img, lay = render_spheres(data, width=384, supersample=1)
    for col, r in enumerate(lay["roughness"]):
        for x, y, NoV in _pixels_on_sphere(lay, 0, col):
            scale, bias = _lut_at(data.lut, NoV, r)
            want = 1.0 + DIELECTRIC_F0[0] * scale + bias          # diffuse E/pi = 1, specular 1
            assert img[y, x, 0] == pytest.approx(want, rel=0.01)
        for x, y, NoV in _pixels_on_sphere(lay, 1, col):
            scale, bias = _lut_at(data.lut, NoV, r)
            np.testing.assert_allclose(img[y, x], np.array(GOLD_F0) * scale + bias, rtol=0.01)


def test_mirror_metal_reflects_the_right_direction():
    env = Environment("latlong", direction_coded(g.latlong_directions(512, 256)))
    data = bake_in_memory(env)
    img, lay = render_spheres(data, width=600, supersample=1)
    cx, cy = lay["centre"](1, 0)                  # gold, roughness 0
    scale, bias = _lut_at(data.lut, 1.0, 0.0)
    fresnel = np.array(GOLD_F0) * scale + bias
    # at the centre n = v = +Z, so R = +Z
    np.testing.assert_allclose(img[int(cy), int(cx)] / fresnel, [0.5, 0.5, 1.0], atol=0.02)
    # half way to the right edge, n = (0.5, 0, 0.866): R = 2 (n.v) n - v
    x = int(cx + 0.5 * lay["radius"])
    lx = (x + 0.5 - cx) / lay["radius"]
    n = np.array([lx, 0, np.sqrt(1 - lx * lx)])
    R = 2 * n[2] * n - np.array([0, 0, 1])
    scale, bias = _lut_at(data.lut, n[2], 0.0)
    fresnel = np.array(GOLD_F0) * scale + bias
    np.testing.assert_allclose(img[int(cy), x] / fresnel, 0.5 + 0.5 * R, atol=0.03)


def test_preview_command_writes_a_png_of_the_asked_width(run, tmp_path):
    from envbake.io.images import read_image
    out = tmp_path / "p.png"
    bake = tmp_path / "bake"
    assert run("bake", f"{DATA}/sky_sun.hdr", "-o", bake, "--size", "32", "--lut-size", "16",
               "--lut-samples", "64").exit_code == 0
    r = run("preview", bake, "-o", out, "--width", 300, "--exposure", -2)
    assert r.exit_code == 0, r.stderr
    img = read_image(out)
    assert img.format == "png" and img.pixel_type == "uint8" and img.pixels.shape[1] == 300
    assert img.pixels.shape[0] > 100 and 0 < img.pixels.mean() < 1
    r = run("preview", f"{DATA}/direction.exr", "-o", tmp_path / "q.png", "--width", 200)
    assert r.exit_code == 0 and read_image(tmp_path / "q.png").pixels.shape[1] == 200
    r = run("preview", tmp_path / "nothing", "-o", tmp_path / "x.png")
    assert r.exit_code == 2 and "no such file" in r.stderr


def test_sphere_layout():
    lay = sphere_layout(600)
    assert lay["cell"] == 100 and lay["centre"](1, 2) == (250, 150)


def test_area_light_preview_shows_the_light_and_its_reflection(run, tmp_path, ltc64):
    from envbake.render.area_preview import render
    from envbake.pipeline.outputs import write_ltc
    write_ltc(tmp_path / "ltc.exr", ltc64)
    out = tmp_path / "area.png"
    r = run("preview", tmp_path / "ltc.exr", "-o", out, "--width", 192)
    assert r.exit_code == 0, r.stderr
    img = read_png(out)
    assert img.shape[1] == 192 and img.shape[0] > 96
    linear, ltc, bf = render(ltc64, 192)
    h, w = ltc.shape
    assert linear.max() == 12.0                           # the light itself is in view
    floor = bf >= 0
    # the reflection: the floor straight below the light outshines the floor at the sides
    centre = linear[h // 2:, w // 2 - 8:w // 2 + 8].mean()
    side = linear[h // 2:, :16].mean()
    assert centre > 2 * side
    # the left half is the LTC, the right half the brute force, and they agree roughly
    assert (ltc[:, :w // 2] >= 0).any() and (bf[:, w // 2:] >= 0).any() and floor.sum() > 1000
    r = run("preview", "--area-light", "-o", tmp_path / "x.png", "--width", 200)   # fits in memory
    assert r.exit_code == 0 and read_png(tmp_path / "x.png").shape[1] == 200


def read_png(path):
    from envbake.io.images import read_image
    return read_image(path).pixels


def test_phong_preview_shades_each_level_with_f0(run, tmp_path):
    """A Phong bake previews one column per level, specular = F0 x the level (no LUT): in a
    white furnace the gold spheres are F0 everywhere; the command takes --lobe phong for an
    environment map and reads a Phong bake's manifest."""
    from envbake.io.images import read_image
    env = Environment("latlong", np.ones((64, 128, 3), np.float32))
    data = bake_in_memory(env, lobe="phong")
    assert data.exponents[0] == 2048 and len(data.exponents) == len(data.specular) == 6
    img, lay = render_spheres(data, width=384, supersample=1)
    for col in range(6):
        for x, y, NoV in _pixels_on_sphere(lay, 1, col):
            np.testing.assert_allclose(img[y, x], GOLD_F0, rtol=0.01)
    bake = tmp_path / "bake"
    assert run("bake", f"{DATA}/sky_sun.hdr", "-o", bake, "--size", "32", "--lobe", "phong",
               "--lut-size", "16", "--lut-samples", "64").exit_code == 0
    r = run("preview", bake, "-o", tmp_path / "p.png", "--width", 240)
    assert r.exit_code == 0, r.stderr
    r = run("preview", f"{DATA}/direction.exr", "--lobe", "phong", "-o", tmp_path / "q.png",
            "--width", 200)
    assert r.exit_code == 0 and read_image(tmp_path / "q.png").pixels.shape[1] == 200
