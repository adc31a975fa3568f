"""`envbake bake IN... --each -o DIR`: one folder per input, byte for byte the single bakes, in
one process; a bad input is reported and the others are still written (exit 1)."""
import os

import numpy as np

from conftest import DATA, invoke

INPUTS = [os.path.join(DATA, "sky_sun.hdr"), os.path.join(DATA, "constant.exr"),
          os.path.join(DATA, "direction_hcross.exr")]
SMALL = ["--size", "32", "--lut-size", "16", "--lut-samples", "64"]


def files(folder):
    return {name: open(os.path.join(folder, name), "rb").read() for name in sorted(os.listdir(folder))}


def test_each_is_byte_identical_to_single_bakes(tmp_path):
    r = invoke("--threads", "2", "bake", *INPUTS, "--each", "-o", tmp_path / "each", *SMALL)
    assert r.exit_code == 0, r.stderr
    assert sorted(os.listdir(tmp_path / "each")) == ["constant", "direction_hcross", "sky_sun"]
    for path in INPUTS:
        name = os.path.splitext(os.path.basename(path))[0]
        single = tmp_path / f"single_{name}"
        assert invoke("--threads", "1", "bake", path, "-o", single, *SMALL).exit_code == 0
        got, want = files(tmp_path / "each" / name), files(single)
        assert list(got) == list(want) == ["brdf_lut.dds", "irradiance.dds", "manifest.json",
                                           "sh.json", "specular.dds"]
        assert got == want, name


def test_a_bad_input_is_reported_and_the_others_written(tmp_path):
    bad = tmp_path / "broken.exr"
    bad.write_bytes(b"not an image" * 10)
    r = invoke("bake", INPUTS[0], bad, INPUTS[1], "--each", "-o", tmp_path / "out", *SMALL)
    assert r.exit_code == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith(f"envbake: error: {bad}: not an image")
    assert "1 of 3 inputs failed" in lines[1]
    assert sorted(os.listdir(tmp_path / "out")) == ["constant", "sky_sun"]      # no broken/
    assert os.path.exists(tmp_path / "out" / "sky_sun" / "manifest.json")


def test_each_needs_a_folder_and_distinct_names(tmp_path):
    r = invoke("bake", *INPUTS, "--each")
    assert r.exit_code == 2 and "-o/--output" in r.stderr
    twin = tmp_path / "sky_sun.hdr"
    twin.write_bytes(open(INPUTS[0], "rb").read())
    r = invoke("bake", INPUTS[0], twin, "--each", "-o", tmp_path / "out", *SMALL)
    assert r.exit_code == 2 and "would both bake into" in r.stderr
    assert not os.path.exists(tmp_path / "out")


def test_each_one_input_matches_the_library(tmp_path):
    """envbake.bake of one input is what --each writes (the dask example maps that)."""
    import envbake
    envbake.bake(INPUTS[1], tmp_path / "api", size=32, lut_size=16, lut_samples=64)
    assert invoke("bake", INPUTS[1], "--each", "-o", tmp_path / "cli", *SMALL).exit_code == 0
    assert files(tmp_path / "api") == files(tmp_path / "cli" / "constant")
    assert np.all(np.isfinite(np.frombuffer(files(tmp_path / "api")["specular.dds"][148:], "<f2")))
