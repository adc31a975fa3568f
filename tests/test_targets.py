"""bake --target as a pipeline sees it: byte-identical files for any --threads, one clear line
for options a target cannot honour, nothing written then; the .env round trip."""
import logging

import numpy as np
import pytest

from envbake.io import babylon_env

from conftest import DATA, invoke


@pytest.mark.parametrize("target", ["babylon", "filament", "bevy"])
def test_target_bakes_are_byte_identical_for_any_thread_count(tmp_path, target):
    outs = []
    for threads in (1, 2):
        out = tmp_path / f"t{threads}"
        r = invoke("--threads", threads, "bake", f"{DATA}/direction.exr", "-o", out, "--size", 32,
                   "--target", target, "-q")
        assert r.exit_code == 0, r.stderr
        outs.append({p.name: p.read_bytes() for p in sorted(out.iterdir())})
    assert outs[0] == outs[1] and len(outs[0]) == 3


@pytest.mark.parametrize("options, needle", [
    (("--target", "filament", "--format", "ktx2"), "--format"),
    (("--target", "babylon", "--ltc"), "--ltc"),
    (("--target", "babylon", "--levels", "4"), "Babylon.js reads all"),
    (("--target", "filament", "--cube-format", "rgb9e5"), "Filament's KTX1 loader"),
    (("--target", "babylon", "--supercompress", "zstd"), "only the bevy target"),
    (("--supercompress", "zstd"), "--format ktx2"),
])
def test_options_a_target_cannot_honour_are_refused(tmp_path, options, needle):
    r = invoke("bake", f"{DATA}/direction.exr", "-o", tmp_path / "out", "--size", 16, *options)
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
               "--target", "bevy", "--cube-format", "rgba16f", "-q")
    assert r.exit_code == 0, r.stderr
    image = ktx2.read_ktx2(tmp_path / "out" / "direction_specular.ktx2")
    assert image.format == "rgba16f" and image.supercompression == "zstd"
