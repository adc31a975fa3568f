"""No writer emits Inf or NaN from finite data: values beyond a pixel format's range are
clamped to its largest finite value, with one warning that counts them."""
import logging
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from envbake.io import dds
from envbake.io.images import read_image, write_image
from envbake.pipeline.outputs import write_cube
from envbake.sphere.geometry import latlong_directions

LARGEST = {"rgba16f": 65504.0, "r11g11b10f": 64512.0, "rgb9e5": 65408.0}   # B of r11g11b10f


def _bright_sun(tmp_path, peak=2e5):
    d = latlong_directions(256, 128)
    img = np.full(d.shape, 0.5, np.float32)
    sun = d @ np.array([0.0, 0.6, -0.8]) > math.cos(math.radians(3.0))
    img[sun] = peak
    path = tmp_path / "sun.exr"
    write_image(path, img, "float")
    return path


def _exe():
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    return exe if os.path.exists(exe) else shutil.which("envbake")


@pytest.mark.parametrize("fmt", ["rgba16f", "r11g11b10f", "rgb9e5"])
def test_a_bright_sun_through_prefilter_writes_no_inf(tmp_path, fmt):
    src = _bright_sun(tmp_path)
    out = tmp_path / "spec.dds"
    r = subprocess.run([_exe(), "prefilter", str(src), "-o", str(out), "--size", "32",
                        "--pixel-format", fmt], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "RuntimeWarning" not in r.stderr and "overflow" not in r.stderr
    warnings_ = [ln for ln in r.stderr.splitlines() if ln]
    assert len(warnings_) == 1 and "clamped" in warnings_[0] and str(out) in warnings_[0], r.stderr
    assert "rgba32f" in warnings_[0]
    count = int(warnings_[0].split("clamped ")[1].split()[0])
    levels = dds.read_dds(out).levels
    assert all(np.isfinite(lv).all() for lv in levels)
    top = levels[0][..., :3]
    assert top.max() == pytest.approx(LARGEST[fmt], rel=1e-3 if fmt != "r11g11b10f" else 0.02)
    assert count >= int((top >= 0.99 * 64512).sum())
    # rgba32f keeps the values, without a warning
    r = subprocess.run([_exe(), "prefilter", str(src), "-o", str(tmp_path / "f.dds"), "--size", "32",
                        "--pixel-format", "rgba32f"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == ""
    assert dds.read_dds(tmp_path / "f.dds").levels[0].max() > 1e5


def test_every_writer_clamps_half(tmp_path, caplog):
    big = np.full((6, 4, 4, 3), 1e6, np.float32)
    big[0, 0, 0] = 1.0
    with caplog.at_level(logging.WARNING, logger="envbake"):
        write_cube(tmp_path / "c.exr", [[big]], "rgba16f", lattice="exr")                   # OpenImageIO
        write_cube(tmp_path / "a.exr", [[big], [big]], "rgba16f", lattice="exr")            # our multi-part writer
        write_image(tmp_path / "l.exr", big[0], "half")
        write_cube(tmp_path / "c.dds", [[big]], "rgba16f")
    for name in ("c.exr", "a.exr", "l.exr"):
        img = read_image(tmp_path / name, all_levels=True)
        for part in img.mips:
            for lv in part:
                assert np.isfinite(lv).all(), name
        assert img.pixels.max() == 65504.0 and img.pixels.min() == 1.0
    assert np.isfinite(dds.read_dds(tmp_path / "c.dds").levels[0]).all()
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 4 and all("clamped" in m for m in messages)
    # counted in values (texels x channels): one face of 16 texels; six faces; the cube arrays
    # once for both cubes and every strip of their chains
    assert "clamped 45 values" in messages[2] and "clamped 285 values" in messages[3]
    once = int(messages[0].split("clamped ")[1].split()[0])
    assert f"clamped {2 * once} values" in messages[1]


def test_values_within_range_are_untouched_and_silent(caplog):
    x = np.array([[[[0.0, 1.5, 65504.0, 1.0]]]], np.float32)
    with caplog.at_level(logging.WARNING, logger="envbake"):
        img = dds.decode_dds(dds.encode_dds([x], "rgba16f"))
    np.testing.assert_array_equal(img.levels[0], x)
    assert not caplog.records
