"""The forms people type first: no -o, the output named after the input in the current
directory, said on stderr; never over an input; several inputs still need -o."""
import os
import shutil
import subprocess
import sys

import pytest

from envbake.io.dds import read_dds

from conftest import DATA


def _exe():
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    return exe if os.path.exists(exe) else shutil.which("envbake")


def _envbake(cwd, *args):
    return subprocess.run([_exe(), *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.fixture
def work(tmp_path):
    shutil.copy(f"{DATA}/sky_sun.hdr", tmp_path / "in.hdr")
    shutil.copy(f"{DATA}/direction.exr", tmp_path / "dir.exr")
    return tmp_path


def test_irradiance_and_prefilter_without_o(work):
    r = _envbake(work, "irradiance", "in.hdr")
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip() == "envbake: wrote in_irradiance.dds"
    d = read_dds(work / "in_irradiance.dds")
    assert d.cube and d.width == 32 and len(d.levels) == 1
    r = _envbake(work, "prefilter", "--levels", "5", "in.hdr")
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip() == "envbake: wrote in_specular.dds"
    d = read_dds(work / "in_specular.dds")
    assert d.cube and d.width == 256 and len(d.levels) == 5
    r = _envbake(work, "-q", "irradiance", "dir.exr")        # -q: not even that line
    assert r.returncode == 0 and r.stderr == "" and (work / "dir_irradiance.dds").exists()


def test_the_pipeline_form_is_silent(work):
    r = _envbake(work, "irradiance", "in.hdr", "-o", "sub/irr.dds", "--size", "8")
    assert r.returncode == 0 and r.stderr == "" and (work / "sub" / "irr.dds").exists()


def test_convert_lut_bake_preview_defaults(work):
    r = _envbake(work, "convert", "in.hdr")
    assert r.returncode == 2 and "--layout" in r.stderr
    r = _envbake(work, "convert", "in.hdr", "--layout", "hcross", "--size", "16")
    assert r.returncode == 0 and (work / "in_hcross.hdr").exists(), r.stderr
    r = _envbake(work, "convert", "dir.exr", "--layout", "cube", "--size", "8")
    assert r.returncode == 0 and read_dds(work / "dir_cube.dds").cube, r.stderr
    r = _envbake(work, "lut", "--size", "8", "--samples", "16")
    assert r.returncode == 0 and r.stderr.strip() == "envbake: wrote brdf_lut.dds"
    assert read_dds(work / "brdf_lut.dds").levels[0].shape == (1, 8, 8, 2)
    r = _envbake(work, "ltc", "--size", "8")
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == ["envbake: wrote ltc_1.dds", "envbake: wrote ltc_2.dds"]
    for name in ("ltc_1.dds", "ltc_2.dds"):
        assert read_dds(work / name).levels[0].shape == (1, 8, 8, 4)
    r = _envbake(work, "bake", "dir.exr", "--size", "16", "--lut-size", "8", "--lut-samples", "16")
    assert r.returncode == 0 and r.stderr.strip() == "envbake: wrote dir/", r.stderr
    assert sorted(os.listdir(work / "dir")) == ["brdf_lut.dds", "irradiance.dds", "manifest.json",
                                                "sh.json", "specular.dds"]
    r = _envbake(work, "bake", "dir.exr", "--container", "exr", "-o", "dir_exr", "--size", "16",
                 "--lut-size", "8", "--lut-samples", "16")
    assert r.returncode == 0 and (work / "dir_exr" / "specular.exr").exists()
    r = _envbake(work, "preview", "dir", "--width", "120")
    assert r.returncode == 0 and (work / "dir_preview.png").exists(), r.stderr


def test_several_inputs_need_o(work):
    for cmd in ("irradiance", "prefilter", "bake"):
        r = _envbake(work, cmd, "in.hdr", "dir.exr")
        assert r.returncode == 2, (cmd, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "-o" in lines[0] and "2 inputs" in lines[0]


def test_never_over_an_input(work):
    before = (work / "in.hdr").read_bytes()
    r = _envbake(work, "convert", "in.hdr", "-o", "in.hdr", "--layout", "latlong")
    assert r.returncode == 2 and "in.hdr" in r.stderr and "input" in r.stderr
    # the default name is the input under another name (a link): refused, input kept
    os.symlink("dir.exr", work / "dir_latlong.exr")
    kept = (work / "dir.exr").read_bytes()
    r = _envbake(work, "convert", "dir.exr", "--layout", "latlong")
    assert r.returncode == 2 and "dir_latlong.exr: is an input" in r.stderr
    assert (work / "dir.exr").read_bytes() == kept
    (work / "in_specular.dds").write_bytes(b"DDS ")         # an unrelated old output: replaced
    r = _envbake(work, "prefilter", "in.hdr", "--size", "8")
    assert r.returncode == 0 and (work / "in_specular.dds").stat().st_size > 100
    os.makedirs(work / "d")
    shutil.copy(work / "in.hdr", work / "d" / "sh.json")
    r = _envbake(work, "bake", "d/sh.json", "-o", "d", "--size", "8")
    assert r.returncode == 2 and "d/sh.json" in r.stderr
    assert (work / "in.hdr").read_bytes() == before


def test_help_shows_the_short_form_first(run):
    for cmd, short in (("irradiance", "$ envbake irradiance sky.exr\n"),
                       ("prefilter", "$ envbake prefilter --levels 5 sky.exr\n"),
                       ("bake", "$ envbake bake sky.hdr\n"), ("lut", "$ envbake lut\n"),
                       ("ltc", "$ envbake ltc\n")):
        text = run(cmd, "--help").stdout
        examples = [ln.strip() for ln in text.splitlines() if ln.strip().startswith("$ envbake")]
        assert examples[0] + "\n" == short.strip() + "\n", (cmd, examples)
        assert any(" -o " in e for e in examples[1:]), (cmd, examples)
