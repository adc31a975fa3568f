"""One name for one thing on the command line: --container is the file container (dds, ktx2,
exr), --pixel-format the texels' format, on every command; --format only the text a command
prints (json, glsl, hlsl, js). The old spellings still work, byte for byte, with one
deprecation line on stderr."""
import os
import re

import pytest
from click.testing import CliRunner

from envbake.cli.main import cli

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data_synthetic")
SKY = os.path.join(DATA, "sky_sun.hdr")
TEXTURE_COMMANDS = ["bake", "prefilter", "irradiance", "convert", "lut", "ltc", "light-texture"]


def envbake(cwd, *args):
    old = os.getcwd()
    os.chdir(cwd)
    try:
        return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    finally:
        os.chdir(old)


def deprecation_lines(result):
    return [line for line in result.stderr.splitlines() if "is deprecated; use" in line]


@pytest.mark.parametrize("command", TEXTURE_COMMANDS)
def test_every_texture_command_takes_both_names(command):
    r = CliRunner().invoke(cli, [command, "--help"])
    assert r.exit_code == 0
    assert "--container" in r.output and "--pixel-format" in r.output
    # --format is shown only where it means the text a command prints
    if command in ("lut", "ltc"):
        line = next(x for x in r.output.splitlines() if x.strip().startswith("--format"))
        assert "glsl" in line and "rg16f" not in line and "dds" not in line
    else:
        assert not re.search(r"^ +--format( \[| {2,}| [A-Z])", r.output, re.M)
    assert "--cube-format" not in r.output and not re.search(r"--lut-format\b", r.output)


# (old arguments, new arguments, output, command before them)
RENAMES = [
    (["--format", "ktx2"], ["--container", "ktx2"], "b", ["bake", SKY, "--size", 8, "--lut-size", 8]),
    (["--cube-format", "rgb9e5"], ["--pixel-format", "rgb9e5"], "b", ["bake", SKY, "--size", 8, "--lut-size", 8]),
    (["--lut-format", "rg32f"], ["--lut-pixel-format", "rg32f"], "b", ["bake", SKY, "--size", 8, "--lut-size", 8]),
    (["--format", "rgba32f"], ["--pixel-format", "rgba32f"], "p.dds", ["prefilter", SKY, "--size", 8]),
    (["--format", "rgba32f"], ["--pixel-format", "rgba32f"], "i.dds", ["irradiance", SKY, "--size", 4]),
    (["--format", "rgba32f"], ["--pixel-format", "rgba32f"], "c.dds", ["convert", SKY, "--layout", "cube", "--size", 8]),
    (["--format", "rg32f"], ["--pixel-format", "rg32f"], "l.dds", ["lut", "--size", 8, "--samples", 16]),
    (["--format", "rgba16f"], ["--pixel-format", "rgba16f"], "t.dds", ["ltc", "--size", 4]),
    (["--format", "rgba32f"], ["--pixel-format", "rgba32f"], "x.dds", ["light-texture", os.path.join(DATA, "constant.exr"), "--levels", 2]),
]


def _files(folder):
    out = {}
    for root, _, names in os.walk(folder):
        for name in names:
            path = os.path.join(root, name)
            with open(path, "rb") as f:
                out[os.path.relpath(path, folder)] = f.read()
    return out


@pytest.mark.parametrize("old,new,output,command", RENAMES,
                         ids=[f"{c[0]} {' '.join(o)}" for o, _, _, c in RENAMES])
def test_the_old_spelling_still_works_with_one_line(tmp_path, old, new, output, command):
    results = {}
    for name, args in (("old", old), ("new", new)):
        folder = tmp_path / name
        folder.mkdir()
        r = envbake(folder, *command, "-o", output, *args)
        assert r.exit_code == 0, r.output
        results[name] = (r, _files(folder))
    (old_run, old_files), (new_run, new_files) = results["old"], results["new"]
    assert deprecation_lines(old_run) == [f"envbake: {' '.join(old)} is deprecated; use {' '.join(new)}"]
    assert deprecation_lines(new_run) == []
    assert old_files == new_files and old_files


def test_prefilter_takes_bakes_container_name(tmp_path):
    """What a user learned on bake works on prefilter: the default name takes the container."""
    r = envbake(tmp_path, "prefilter", SKY, "--size", 8, "--container", "ktx2")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "sky_sun_specular.ktx2").exists()
    r = envbake(tmp_path, "prefilter", SKY, "--size", 8, "--format", "ktx2")     # the old name
    assert r.exit_code == 0 and deprecation_lines(r) == [
        "envbake: --format ktx2 is deprecated; use --container ktx2"]


@pytest.mark.parametrize("args,message", [
    (["prefilter", SKY, "-o", "a.dds", "--container", "ktx2"], "--container says ktx2"),
    (["prefilter", SKY, "-o", "a.dds", "--pixel-format", "rgba16f", "--format", "rgba32f"], "disagree"),
    (["bake", SKY, "-o", "b", "--pixel-format", "rgba16f", "--cube-format", "rgba32f"], "disagree"),
    (["lut", "-o", "l.exr", "--container", "dds"], "--container says dds"),
])
def test_contradictions_are_usage_errors(tmp_path, args, message):
    r = envbake(tmp_path, *args, "--size", 8)
    assert r.exit_code == 2 and message in r.stderr, r.stderr
    assert not any(p.is_file() for p in tmp_path.rglob("*"))


def test_text_formats_keep_format(tmp_path):
    r = envbake(tmp_path, "lut", "--format", "glsl")
    assert r.exit_code == 0 and "envbakeSpecular" in r.stdout and not deprecation_lines(r)
