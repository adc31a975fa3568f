"""Huge inputs read in strips and halved as they come (#32): the same bits as the whole image,
every output the same as from the full-size image. The sizes where this starts (4096 texels
wide) are lowered here so that small files show it; benchmarks/level0.py measures 16k inputs."""
import logging
import os
import sys

import numpy as np
import pytest

import envbake
from conftest import DATA
from envbake.errors import InputError
from envbake.io.images import write_image
from envbake.pipeline import inputs

sys.path.insert(0, DATA)
from generate import sky_sun_latlong  # noqa: E402


@pytest.fixture
def small_working_width(monkeypatch):
    """Halve down to 128 texels wide instead of 4096."""
    monkeypatch.setattr(inputs, "MIN_WORKING_WIDTH", 128)


@pytest.fixture(scope="module")
def sky(tmp_path_factory):
    """A 2048 x 1024 float sky with a sun, some negative texels and a band of noise."""
    img = sky_sun_latlong(2048)
    img[100:103, 200:900] = -0.5
    img[600:680] *= np.random.default_rng(3).uniform(0.5, 1.5, (80, 2048, 1)).astype(np.float32)
    path = tmp_path_factory.mktemp("huge") / "sky.exr"
    write_image(path, img, "float")
    return path


def test_the_rule_for_halving():
    """Halved while at least 4096 wide and the resampling to the largest face would halve it
    anyway (more than 16 x its texels): a 16k latlong for the default bake (largest face 512)
    is worked at 4096, a 32k one too; an 8k one for a 4096 face is kept."""
    assert inputs.working_halvings(16384, 8192, 512) == 2
    assert inputs.working_halvings(32768, 16384, 512) == 3
    assert inputs.working_halvings(8192, 4096, 512) == 1
    assert inputs.working_halvings(8192, 4096, 4096) == 0
    assert inputs.working_halvings(16384, 8192, None) == 0
    assert inputs.working_halvings(16383, 8192, 1) == 0


@pytest.mark.parametrize("rows", [32, 48, 1000])
def test_strips_give_the_whole_images_bits(small_working_width, sky, caplog, rows):
    """Read in strips (any height; a strip holds whole halved rows) or whole: the same halved
    image to the bit, and the same one warning counting every clamped texel."""
    caplog.set_level(logging.WARNING, "envbake")
    whole = inputs.load_environment(sky, working_size=16, strip_rows=0)
    warned = [r.getMessage() for r in caplog.records]
    caplog.clear()
    strips = inputs.load_environment(sky, working_size=16, strip_rows=rows)
    assert whole.pixels.shape == (64, 128, 3)
    assert np.array_equal(strips.pixels, whole.pixels)
    assert [r.getMessage() for r in caplog.records] == warned and "6300 negative" in warned[0]
    in_space = [inputs.load_environment(sky, working_size=16, strip_rows=r, input_space="ACEScg").pixels
                for r in (0, rows)]
    assert np.array_equal(*in_space)


def test_a_bad_texel_is_refused_as_from_the_whole_image(small_working_width, tmp_path):
    """NaN and Inf anywhere in the file: the same one-line refusal naming every count (the
    strips are all read first), and with --sanitize the same repaired image."""
    img = sky_sun_latlong(512)
    img[3, 5, 0] = np.nan
    img[250, 7, 1] = np.inf
    path = tmp_path / "bad.exr"
    write_image(path, img, "float")
    messages = []
    for rows in (0, 64):
        with pytest.raises(InputError) as info:
            inputs.load_environment(path, working_size=8, strip_rows=rows)
        messages.append(str(info.value))
    assert messages[0] == messages[1] and "1 NaN and 1 Inf" in messages[0]
    fixed = [inputs.load_environment(path, working_size=8, strip_rows=r, sanitize=True).pixels
             for r in (0, 64)]
    assert np.array_equal(*fixed) and np.isfinite(fixed[0]).all()


def _files(folder):
    return {name: open(os.path.join(folder, name), "rb").read() for name in sorted(os.listdir(folder))}


BAKE = dict(size=16, levels=2, source_size=16, lut_size=8)       # largest face 128: one halving


def test_a_bake_from_strips_is_byte_identical(small_working_width, sky, tmp_path, monkeypatch):
    """`bake` reading the input in strips of 64 rows, or whole and then halved: the same
    files, byte for byte."""
    for rows, name in ((64, "strips"), (0, "whole")):
        monkeypatch.setattr(inputs, "STRIP_ROWS", rows)
        envbake.bake([str(sky)], str(tmp_path / name), **BAKE)
    assert _files(tmp_path / "strips") == _files(tmp_path / "whole")
    import json
    record = json.loads(_files(tmp_path / "strips")["manifest.json"])["sources"][0]
    assert record["size"] == [2048, 1024] and record["read_as"]["size"] == [1024, 512]


def test_halving_as_read_changes_no_cube(small_working_width, sky):
    """The specular chain of the image halved as it was read for the largest face the bake
    makes is the chain of the full image: that resampling halves it the same way itself."""
    from envbake.lighting.specular import largest_face
    halved = inputs.load_environment(sky, working_size=largest_face(16, 16))
    full = inputs.load_environment(sky)
    assert halved.pixels.shape[1] == full.pixels.shape[1] // 2
    for a, b in zip(envbake.prefilter(halved, size=16, levels=3, source_size=16),
                    envbake.prefilter(full, size=16, levels=3, source_size=16)):
        assert np.array_equal(a, b)
