"""BC6H (unsigned, DXGI 95 / BC6H_UFLOAT_BLOCK), encoded by Intel's ISPC Texture Compressor
and decoded by an independent decoder, OpenImageIO's DDS reader: the error per level against
the uncompressed bake, shrinking from veryfast to slow; whole padded blocks below 4 x 4;
clamping above 65504; determinism.

OpenImageIO decodes the top level of a block-compressed DDS cube map but not its smaller
levels (it mis-seeks them), so each level is decoded from a one-level cube file holding the
same blocks; the whole chains are checked in a real OpenGL driver (test_opengl.py)."""
import logging
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio
import pytest

import envbake
from envbake.io import dds
from envbake.lighting.colour import luminance_weights
from envbake.sphere.environment import Environment
from envbake.sphere.geometry import latlong_directions

from conftest import DATA, nvddsinfo

W = luminance_weights()


def oiio_decode(path):
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    spec = inp.spec()
    assert spec.get_string_attribute("compression") == "BC6HU"
    data = np.asarray(inp.read_image(0, 0, 0, 3, "float"))
    inp.close()
    return data


def level_errors(chain, quality, tmp_path):
    """Mean relative luminance error of every level, BC6H-encoded and decoded by OIIO."""
    errors = []
    for m, level in enumerate(chain):
        path = tmp_path / f"level{m}_{quality}.dds"
        path.write_bytes(dds.encode_dds([level], "bc6h", cube=True, bc6h_quality=quality))
        n = level.shape[1]
        got = oiio_decode(path).reshape(6, n, n, 3) @ W
        want = level @ W
        errors.append(float(np.mean(np.abs(got - want) / want)))
    return errors


@pytest.fixture(scope="module")
def chains():
    sys.path.insert(0, DATA)
    from generate import sky
    smooth = Environment("latlong", sky(latlong_directions(512, 256)).astype(np.float32))
    sun = envbake.load_environment(f"{DATA}/sky_sun.hdr")
    return {"smooth sky": envbake.prefilter(smooth, size=128),
            "sun": envbake.prefilter(sun, size=128)}


def test_decoded_error_per_level_and_by_quality(chains, tmp_path):
    errors = {(name, q): level_errors(chain, q, tmp_path) for name, chain in chains.items()
              for q in ("veryfast", "basic", "slow")}
    for (name, q), e in errors.items():
        print(name, q, " ".join(f"{x * 100:.2f}%" for x in e))
    # basic: under 1% on every level of the smooth sky, and on every level of the sun map
    # whose faces hold at least 4 x 4 blocks; on its 8 x 8 level (roughness 1, the sun's
    # glow and the horizon inside 45-degree blocks) BC6H's endpoint precision gives ~1.8%
    assert max(errors["smooth sky", "basic"]) < 0.01
    sun = errors["sun", "basic"]
    assert max(sun[:-1]) < 0.01 and sun[-1] < 0.02
    for name in chains:
        assert sum(errors[name, "veryfast"]) > sum(errors[name, "slow"])
        assert sum(errors[name, "basic"]) <= sum(errors[name, "veryfast"])


def test_the_command_writes_the_same_blocks_and_pads_small_levels(run, tmp_path):
    out = tmp_path / "spec.dds"
    assert run("prefilter", f"{DATA}/sky_sun.hdr", "-o", out, "--size", 16, "--levels", 5,
               "--pixel-format", "bc6h").exit_code == 0
    head = dds.read_dds(out, decode=False)
    assert head.format == "bc6h" and head.level_sizes == [(16, 16), (8, 8), (4, 4), (2, 2), (1, 1)]
    data = out.read_bytes()
    # 6 faces x (16 + 4 + 1 + 1 + 1 blocks) of 16 bytes after the 148-byte header
    assert len(data) == 148 + 6 * 16 * (16 + 4 + 1 + 1 + 1)
    ref = tmp_path / "ref.dds"
    assert run("prefilter", f"{DATA}/sky_sun.hdr", "-o", ref, "--size", 16, "--levels", 5,
               "--pixel-format", "rgba32f").exit_code == 0
    top = dds.read_dds(ref).levels[0][..., :3]
    decoded = oiio_decode(out).reshape(top.shape)
    assert np.median(np.abs(decoded @ W - top @ W) / (top @ W)) < 0.01
    r = subprocess.run([nvddsinfo(), str(out)], capture_output=True, text=True)
    assert r.returncode == 0 and "DXGI Format: 95" in r.stdout and "Mipmap count: 5" in r.stdout


def test_clamped_above_65504_with_a_warning_and_deterministic(caplog):
    faces = np.full((6, 8, 8, 3), 1e6, np.float32)
    faces[0, :4, :4] = 2.0
    faces[1] = -3.0
    with caplog.at_level(logging.WARNING, logger="envbake"):
        a = dds.encode_dds([faces], "bc6h", cube=True, target="x.dds")
    assert any("clamped" in r.getMessage() and "65504" in r.getMessage() for r in caplog.records)
    assert a == dds.encode_dds([faces], "bc6h", cube=True)
    import tempfile
    with tempfile.NamedTemporaryFile(suffix=".dds") as f:
        f.write(a)
        f.flush()
        got = oiio_decode(f.name).reshape(6, 8, 8, 3)
    assert np.isfinite(got).all() and got.max() <= 65504 and got[1].max() == 0
    assert got[0, :4, :4] == pytest.approx(2.0, rel=0.01)
    assert got[2].min() == pytest.approx(65504, rel=0.01)


def test_threads_do_not_change_the_bytes(tmp_path):
    import os
    import shutil
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    exe = exe if os.path.exists(exe) else shutil.which("envbake")
    outs = []
    for threads in ("1", "2"):
        out = tmp_path / f"t{threads}.ktx2"
        r = subprocess.run([exe, "--threads", threads, "prefilter", f"{DATA}/sky_sun.hdr", "-o",
                            str(out), "--size", "32", "--pixel-format", "bc6h"], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1] and outs[0][:12] == b"\xabKTX 20\xbb\r\n\x1a\n"
