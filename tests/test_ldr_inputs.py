"""Inputs as users have them: LDR panoramas (8/16-bit PNG, JPEG, TIFF) decoded from sRGB by
default, --input-transfer, and latlongs a texel or so off 2:1."""
import json
import logging
import os

import numpy as np
import OpenImageIO as oiio
import pytest

import envbake
from conftest import invoke
from envbake.errors import InputError

RNG = np.random.default_rng(7)


def write_integer(path, values, pixel_type):
    """values (H, W, 3) in 0..1 stored as the integer type OpenImageIO writes for `path`."""
    spec = oiio.ImageSpec(values.shape[1], values.shape[0], 3, pixel_type)
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec)
    out.write_image(np.ascontiguousarray(values, np.float32))
    out.close()
    inp = oiio.ImageInput.open(str(path))
    stored = np.asarray(inp.read_image(0, 0, 0, 3, "float"), np.float32)   # what the file holds
    inp.close()
    return stored


def srgb_eotf(v):
    """colour-science's sRGB decoding: the reference, computed another way."""
    import colour
    return colour.models.eotf_sRGB(np.asarray(v, np.float64))


@pytest.mark.parametrize("name, pixel_type", [("pano.png", "uint8"), ("pano16.png", "uint16"),
                                              ("pano.jpg", "uint8"), ("pano.tif", "uint8"),
                                              ("pano16.tif", "uint16")])
def test_integer_inputs_are_decoded_from_srgb(tmp_path, caplog, name, pixel_type):
    values = RNG.uniform(0, 1, (32, 64, 3)).astype(np.float32)
    stored = write_integer(tmp_path / name, values, pixel_type)
    with caplog.at_level(logging.WARNING, logger="envbake"):
        env = envbake.load_environment(tmp_path / name)
    assert env.transfer == "srgb"
    np.testing.assert_allclose(env.pixels, srgb_eotf(stored), rtol=1e-6, atol=1e-7)
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "no highlights" in warnings[0] and name in warnings[0]
    linear = envbake.load_environment(tmp_path / name, input_transfer="linear")
    assert linear.transfer == "linear" and np.array_equal(linear.pixels, stored)


def test_a_stored_half_is_a_fifth_in_linear(tmp_path):
    """The issue's figure: a stored 0.5 is used as 0.214, not 0.5."""
    write_integer(tmp_path / "grey.png", np.full((16, 32, 3), 128 / 255, np.float32), "uint8")
    env = envbake.load_environment(tmp_path / "grey.png")
    assert env.pixels.max() == pytest.approx(0.2158605, abs=1e-6)


def test_float_inputs_stay_linear_without_a_warning(tmp_path, caplog):
    values = RNG.uniform(0, 4, (32, 64, 3)).astype(np.float32)
    write_integer(tmp_path / "hdr.tif", values, "float")
    with caplog.at_level(logging.WARNING, logger="envbake"):
        env = envbake.load_environment(tmp_path / "hdr.tif")
    assert env.transfer == "linear" and np.array_equal(env.pixels, values)
    assert not caplog.records
    srgb = envbake.load_environment(tmp_path / "hdr.tif", input_transfer="srgb")
    np.testing.assert_allclose(srgb.pixels, srgb_eotf(values), rtol=1e-6)


def test_manifest_and_metadata_say_how_the_input_was_decoded(tmp_path):
    write_integer(tmp_path / "pano.png", RNG.uniform(0, 1, (32, 64, 3)), "uint8")
    r = invoke("bake", tmp_path / "pano.png", "-o", tmp_path / "bake", "--size", "16",
               "--lut-size", "8", "--lut-samples", "16")
    assert r.exit_code == 0 and r.stderr.count("warning") == 1, r.stderr
    manifest = json.load(open(tmp_path / "bake" / "manifest.json"))
    assert manifest["sources"][0]["transfer"].startswith("sRGB decoded to linear")
    r = invoke("prefilter", tmp_path / "pano.png", "-o", tmp_path / "spec.exr", "--size", "16")
    assert r.exit_code == 0
    inp = oiio.ImageInput.open(str(tmp_path / "spec.exr"))
    assert inp.spec().getattribute("envbake:input_transfer").startswith("sRGB decoded")
    inp.close()
    r = invoke("bake", tmp_path / "pano.png", "-o", tmp_path / "lin", "--size", "16",
               "--input-transfer", "linear", "--lut-size", "8", "--lut-samples", "16")
    assert r.exit_code == 0
    assert json.load(open(tmp_path / "lin" / "manifest.json"))["sources"][0]["transfer"] == \
        "linear (as stored)"


@pytest.mark.parametrize("width, height", [(1023, 511), (1000, 501), (1024, 512)])
def test_near_2_1_latlongs_are_read(tmp_path, caplog, width, height):
    path = tmp_path / "near.exr"
    write_integer(path, np.full((height, width, 3), 2.0, np.float32), "float")
    with caplog.at_level(logging.WARNING, logger="envbake"):
        env = envbake.load_environment(path)
    assert env.kind == "latlong" and env.pixels.shape == (height, width, 3)
    warned = [r for r in caplog.records if "not exactly 2:1" in r.getMessage()]
    assert len(warned) == (0 if width == 2 * height else 1)
    # a constant stays constant through the whole pipeline: L00 = sqrt(4 pi) L
    assert envbake.sh(env).radiance[0, 0] == pytest.approx(np.sqrt(4 * np.pi) * 2.0, rel=1e-4)


def test_far_from_2_1_is_refused_as_a_latlong(tmp_path):
    path = tmp_path / "wide.exr"
    write_integer(path, np.ones((500, 1080, 3), np.float32), "float")
    with pytest.raises(InputError) as e:
        envbake.load_environment(path)
    message = str(e.value)
    assert "latlong" in message and "2:1" in message and "faces" not in message
    assert "1000x500" in message
    r = invoke("sh", path)
    assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1
