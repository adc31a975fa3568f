"""bake --target as a pipeline sees it: byte-identical files for any --threads, one clear line
for options a target cannot honour, nothing written then; the .env round trip."""
import logging

import numpy as np
import pytest

from envbake.io import babylon_env

from conftest import DATA, invoke


@pytest.mark.parametrize("target, files", [("babylon", 3), ("filament", 3), ("bevy", 3),
                                           ("cesium", 4), ("playcanvas", 3)])
def test_target_bakes_are_byte_identical_for_any_thread_count(tmp_path, target, files):
    outs = []
    for threads in (1, 2):
        out = tmp_path / f"t{threads}"
        size = () if target == "playcanvas" else ("--size", 32)       # its atlas is fixed
        r = invoke("--threads", threads, "bake", f"{DATA}/direction.exr", "-o", out, *size,
                   "--target", target, "-q")
        assert r.exit_code == 0, r.stderr
        outs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())})
    assert outs[0] == outs[1] and len(outs[0]) == files


@pytest.mark.parametrize("options, needle", [
    (("--target", "filament", "--container", "ktx2"), "--container"),
    (("--target", "babylon", "--ltc"), "--ltc"),
    (("--target", "babylon", "--levels", "4"), "Babylon.js reads all"),
    (("--target", "filament", "--pixel-format", "rgb9e5"), "Filament's KTX1 loader"),
    (("--target", "babylon", "--supercompress", "zstd"), "only the bevy target"),
    (("--supercompress", "zstd"), "--container ktx2"),
    (("--target", "cesium", "--pixel-format", "rgb9e5"), "Cesium's KTX2 loader"),
    (("--target", "cesium", "--supercompress", "zstd"), "only the bevy target"),
    (("--target", "playcanvas", "--size", "128"), "512 x 512 RGBP"),
    (("--target", "playcanvas", "--pixel-format", "rgba16f"), "512 x 512 RGBP"),
    (("--target", "playcanvas", "--levels", "5"), "7 levels"),
    (("--target", "playcanvas", "--window", "hann"), "exact E/pi"),
])
def test_options_a_target_cannot_honour_are_refused(tmp_path, options, needle):
    size = () if "playcanvas" in options else ("--size", 16)
    r = invoke("bake", f"{DATA}/direction.exr", "-o", tmp_path / "out", *size, *options)
    assert r.exit_code == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "out" / "manifest.json").exists()


def test_one_input_per_target_bake(tmp_path):
    r = invoke("bake", f"{DATA}/direction.exr", f"{DATA}/sky_sun.hdr", "-o", tmp_path / "out",
               "--target", "bevy")
    assert r.exit_code == 2 and "one environment" in r.stderr


def test_rgbd_round_trip_and_clamp(caplog):
    x = np.array([[[0.0, 0.0, 0.0], [0.5, 0.25, 0.125], [3.0, 200.0, 1.0], [300.0, 1.0, 1.0]]])
    back = babylon_env.rgbd_decode(babylon_env.rgbd_encode(x))
    # 8 bits per channel, shared scale: each channel within 1% of the texel's largest
    err = np.abs(back[0, :3] - x[0, :3]).max(axis=1)
    assert (err <= 0.01 * x[0, :3].max(axis=1) + 1e-6).all(), err
    assert back[0, 3, 0] == pytest.approx(255.0, rel=1e-6)       # RGBD ends at 255
    levels = [np.full((6, n, n, 3), 0.5, np.float32) for n in (4, 2, 1)]
    levels[0][0, 0, 0] = 1000.0
    poly = {k: [0.1, 0.2, 0.3] for k in babylon_env.POLYNOMIAL_TERMS}
    with caplog.at_level(logging.WARNING, logger="envbake"):
        data = babylon_env.encode_env(levels, poly, 0.8, "t.env")
    assert any("clamped 3 values above 255" in r.getMessage() for r in caplog.records)
    manifest, back = babylon_env.decode_env(data)
    assert manifest["irradiance"]["xy"] == [0.1, 0.2, 0.3] and manifest["width"] == 4
    assert np.allclose(back[1], 0.5, rtol=0.01) and back[0][0, 0, 0, 0] == pytest.approx(255, rel=1e-6)


@pytest.fixture(scope="module")
def target_bakes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("targets")
    for target in ("babylon", "filament"):
        r = invoke("bake", f"{DATA}/sky_sun.hdr", "-o", folder / target, "--size", 32,
                   "--target", target, "-q")
        assert r.exit_code == 0, r.stderr
    return folder


def test_engine_files_are_inputs_and_info_reads_them(target_bakes):
    env, ktx = target_bakes / "babylon" / "sky_sun.env", target_bakes / "filament" / "sky_sun_ibl.ktx"
    r = invoke("info", env, ktx)
    assert r.exit_code == 0, r.stderr
    assert "container env, format rgbd png, layout cube" in r.stdout and "6 level(s)" in r.stdout
    assert "container ktx, format r11g11b10f" in r.stdout and "sh: " in r.stdout
    for path in (env, ktx):
        r = invoke("sh", path)
        assert r.exit_code == 0 and '"bands": 3' in r.stdout, r.stderr


@pytest.mark.parametrize("command", ["preview", "view"])
def test_preview_and_view_say_what_a_target_bake_is(target_bakes, tmp_path, command):
    r = invoke(command, target_bakes / "filament", "-o", tmp_path / ("x.png" if command == "preview" else "x.html"))
    assert r.exit_code == 2 and "--target filament bake" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_a_target_takes_an_explicit_cube_format(tmp_path):
    from envbake.io import ktx2
    r = invoke("bake", f"{DATA}/direction.exr", "-o", tmp_path / "out", "--size", 16,
               "--target", "bevy", "--pixel-format", "rgba16f", "-q")
    assert r.exit_code == 0, r.stderr
    image = ktx2.read_ktx2(tmp_path / "out" / "direction_specular.ktx2")
    assert image.format == "rgba16f" and image.supercompression == "zstd"


def test_rgbp_round_trip_and_clamp(caplog):
    from envbake.io import playcanvas_atlas as pa
    x = np.array([[0.0, 0.0, 0.0], [0.02, 0.3, 0.9], [3.0, 40.0, 1.0], [100.0, 1.0, 1.0]])
    with caplog.at_level(logging.WARNING, logger="envbake"):
        rgbp = pa.rgbp_encode(x, "t.png")
    assert any("clamped 1 values above 64" in r.getMessage() for r in caplog.records)
    back = pa.rgbp_decode(rgbp).astype(np.float64)
    # sqrt(c) in 8 bits of a scale within 7/255 above the texel's largest: half a step off
    top = np.maximum(1.0, np.sqrt(np.minimum(x, 64.0)).max(axis=1, keepdims=True)) + 7 / 255
    assert (np.abs(np.sqrt(back) - np.sqrt(np.minimum(x, 64.0))) <= 0.5 * top / 255 + 1e-6).all()
    assert back[3, 0] == 64.0 and np.array_equal(rgbp[0], [0, 0, 0, 255])


def test_atlas_seams_hold_the_panorama_past_its_edges():
    """Each border texel of a rect holds the inner texel whose direction is the border texel's
    own (the panorama's formula continued past u = 0, 1 and over the poles)."""
    from envbake.io import playcanvas_atlas as pa
    from envbake.sphere.geometry import latlong_direction
    for w, h in [(16, 8), (8, 4), (64, 32)]:
        u, v = pa.rect_coordinates(w, h)
        dirs = np.array([[latlong_direction(a, b) for a, b in zip(ru, rv)] for ru, rv in zip(u, v)])
        seamed = pa.with_seam(dirs[1:-1, 1:-1])
        assert np.allclose(seamed, dirs, atol=1e-12), (w, h)


def test_prefilter_at_directions_is_the_chains_estimator():
    """prefilter_directions at a cube level's own texel directions gives that level."""
    from envbake.lighting.specular import prefilter_directions, prefilter_environment
    from envbake.pipeline.inputs import load_environment
    from envbake.sphere.geometry import cube_directions
    env = load_environment(f"{DATA}/sky_sun.hdr")
    chain = prefilter_environment(env, size=32, levels=3)
    dirs = [(cube_directions(n).reshape(-1, 3), r) for n, r in ((16, 0.5), (8, 1.0))]
    at = prefilter_directions(env, dirs, size=32)
    for level, values in zip(chain[1:], at):
        assert np.array_equal(values.reshape(level.shape), level)


@pytest.fixture(scope="module")
def engine_bakes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("engines")
    for name, options in {"cesium": ("--size", 32), "playcanvas": ()}.items():
        r = invoke("bake", f"{DATA}/sky_sun.hdr", "-o", folder / name, "--target", name, "-q", *options)
        assert r.exit_code == 0, r.stderr
    return folder


@pytest.mark.parametrize("target", ["cesium", "playcanvas"])
def test_check_passes_an_engine_bake_in_its_frame(engine_bakes, target):
    r = invoke("check", engine_bakes / target, "-s", f"{DATA}/sky_sun.hdr", "--samples", 128)
    assert r.exit_code == 0, r.stdout
    names = {"cesium": ("sky_sun_specular.ktx2", "sky_sun_sh.json"),
             "playcanvas": ("sky_sun_envAtlas.png", "sky_sun_skybox.png", "E/pi (ambient)", "seams")}
    assert all(n in r.stdout for n in names[target]), r.stdout


def test_check_fails_cesium_sh_times_pi_and_says_so(engine_bakes, tmp_path):
    import json
    import shutil
    shutil.copytree(engine_bakes / "cesium", tmp_path / "pi")
    path = tmp_path / "pi" / "sky_sun_sh.json"
    doc = json.loads(path.read_text())
    doc["sphericalHarmonicCoefficients"] = (np.pi * np.asarray(doc["sphericalHarmonicCoefficients"])).tolist()
    path.write_text(json.dumps(doc))
    r = invoke("check", tmp_path / "pi", "-s", f"{DATA}/sky_sun.hdr", "--samples", 64)
    assert r.exit_code == 1 and "stores E, pi times E/pi" in r.stdout, r.stdout


def test_check_fails_a_mirrored_playcanvas_atlas(engine_bakes, tmp_path):
    import shutil
    from envbake.io import playcanvas_atlas as pa
    shutil.copytree(engine_bakes / "playcanvas", tmp_path / "m")
    path = tmp_path / "m" / "sky_sun_envAtlas.png"
    atlas = pa.rgbp_encode(pa.read_rgbp_png(path), warn=False)
    for x, y, w, h in [*pa.SHINY, *pa.GGX.values(), pa.AMBIENT]:
        atlas[y:y + h, x:x + w] = pa.with_seam(atlas[y + 1:y + h - 1, x + 1:x + w - 1][:, ::-1])
    pa.write_rgbp_png(path, atlas)
    r = invoke("check", tmp_path / "m", "-s", f"{DATA}/sky_sun.hdr", "--samples", 64, "--kind", "specular")
    assert r.exit_code == 1 and "mirror" in r.stdout, r.stdout
