"""One options type: BakeOptions (envbake/pipeline/options.py) is what the CLI builds, what
envbake.bake takes (or its keywords), what the manifest records and what check reads back."""
import dataclasses
import json
import os
import warnings

import pytest
from click.testing import CliRunner

import envbake
from envbake.cli.main import cli
from envbake.errors import UsageError
from envbake.pipeline.options import BakeOptions

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data_synthetic")
SKY = os.path.join(DATA, "sky_sun.hdr")


def files(folder):
    return {name: open(os.path.join(folder, name), "rb").read() for name in sorted(os.listdir(folder))}


def test_the_cli_names_every_option():
    """Every field of BakeOptions is an option of `envbake bake`, named after it."""
    from envbake.pipeline.options import option_name
    flags = {p.name: p.opts for p in cli.commands["bake"].params}
    for f in dataclasses.fields(BakeOptions):
        assert option_name(f.name) in flags.get(f.name, ()), f.name


def test_keywords_object_and_cli_bake_the_same_bytes(tmp_path):
    options = BakeOptions(size=16, lut_size=8, container="ktx2", pixel_format="rgb9e5",
                          rotate=90.0, mirror="x", irradiance_size=8)
    envbake.bake(SKY, tmp_path / "object", options)
    envbake.bake(SKY, tmp_path / "keywords", size=16, lut_size=8, container="ktx2",
                 pixel_format="rgb9e5", rotate=90.0, mirror="x", irradiance_size=8)
    r = CliRunner().invoke(cli, ["bake", SKY, "-o", str(tmp_path / "cli"),
                                 *options.command_line()], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    a, b, c = (files(tmp_path / n) for n in ("object", "keywords", "cli"))
    assert a == b == c and "specular.ktx2" in a
    manifest = json.loads(a["manifest.json"])
    assert manifest["options"] == options.record()
    assert BakeOptions.from_record(manifest["options"]) == options


def test_size_keyword_and_the_old_api_names(tmp_path):
    manifest = envbake.bake(SKY, tmp_path / "a", size=16, lut_size=8)
    assert manifest["options"]["size"] == 16
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        old = envbake.bake(SKY, tmp_path / "b", size=16, lut_size=8, format="exr",
                           cube_format="rgba32f")
    assert any(issubclass(w.category, DeprecationWarning) for w in caught)
    assert old["options"]["container"] == "exr" and old["options"]["pixel_format"] == "rgba32f"
    with pytest.raises(UsageError, match="no option sizes"):
        envbake.bake(SKY, tmp_path / "c", sizes=16)
    assert not (tmp_path / "c").exists()


def test_options_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        BakeOptions().size = 8


def test_check_reads_the_source_as_it_was_baked(tmp_path):
    """A bake made with frame options passes check without them: check takes them from the
    manifest's options, and reports them."""
    source = os.path.join(DATA, "direction.exr")
    envbake.bake(source, tmp_path / "m", size=16, lut_size=8, mirror="z", rotate=90.0)
    result = envbake.check(tmp_path / "m", source, samples=64)
    assert result.passed, result.figures
    assert result.baked_with == ["--size", "16", "--lut-size", "8", "--rotate", "90", "--mirror", "z"]
    told = envbake.check(tmp_path / "m", source, samples=64, rotate=0.0, mirror="x")
    assert not told.passed          # options given are used as given
