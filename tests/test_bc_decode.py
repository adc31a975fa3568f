"""Block-compressed cube maps read back: BC6H (what `--cube-format bc6h` writes, and engines
export) and BC1-BC7, in DDS and KTX2, in `check`, `info` and every command reading a cube.

References computed another way: OpenImageIO reading the whole file (the top level of a
compressed cube, which is what it reads), texture2ddecoder (an independent block decoder, for
the 8-bit formats), and the texels BC6H was encoded from."""
import json

import numpy as np
import OpenImageIO as oiio
import pytest

import envbake
from conftest import DATA, invoke
from envbake.io import dds, ktx2
from envbake.io.bc6h import decode_blocks
from envbake.io.formats import FORMATS

RNG = np.random.default_rng(3)


def smooth_chain(n=16, levels=5):
    """A smooth HDR cube chain (BC6H keeps such texels within a few percent)."""
    from envbake.sphere.geometry import cube_directions
    chain = []
    for m in range(levels):
        d = cube_directions(max(1, n >> m))
        sun = 8.0 * np.maximum(d @ np.array([0.3, 0.8, 0.5]), 0)[..., None]
        chain.append(((1.0 + sun + 0.2 * d) * np.array([1.0, 0.8, 0.6])).astype(np.float32))
    return chain


def oiio_top_level(path):
    inp = oiio.ImageInput.open(str(path))
    pixels = np.asarray(inp.read_image(0, 0, 0, 3, "float"), np.float32)
    inp.close()
    return pixels


def test_bc6h_cube_matches_openimageio_and_its_source(tmp_path):
    chain = smooth_chain()
    path = tmp_path / "probe.dds"
    path.write_bytes(dds.encode_dds(chain, "bc6h", cube=True))
    d = dds.read_dds(path)
    assert d.format == "bc6h" and [lv.shape for lv in d.levels] == [c.shape for c in chain]
    n = chain[0].shape[1]
    np.testing.assert_array_equal(d.levels[0].reshape(6 * n, n, 3), oiio_top_level(path))
    for got, want in zip(d.levels, chain):          # every level, the 2x2 and 1x1 included
        assert np.abs(got - want).max() <= 0.1 * want.max()
        assert (np.abs(got - want) / want).mean() <= 0.05     # BC6H basic, faces of 16 down to 1
    k = tmp_path / "probe.ktx2"
    k.write_bytes(ktx2.encode_ktx2(chain, "bc6h", cube=True))
    for a, b in zip(ktx2.read_ktx2(k).levels, d.levels):
        np.testing.assert_array_equal(a, b)


def test_bc6h_bakes_are_audited_and_inspected(tmp_path):
    sky = f"{DATA}/sky_sun.hdr"
    for container in ("dds", "ktx2"):
        out = tmp_path / container
        r = invoke("bake", sky, "-o", out, "--size", "32", "--pixel-format", "bc6h",
                   "--container", container, "--lut-size", "16", "--lut-samples", "64")
        assert r.exit_code == 0, r.stderr
        r = invoke("check", out, "-s", sky)
        assert r.exit_code == 0 and "pass" in r.stdout, r.stdout
        r = invoke("info", out / f"specular.{container}", "--json")
        info = json.loads(r.stdout)[0] if r.stdout.lstrip().startswith("[") else json.loads(r.stdout)
        assert info["format"] == "bc6h" and info["decoded"] and info["channels"][0]["max"] > 1
        # a BC6H probe as an input: every command that reads a cube
        r = invoke("bake", out / f"specular.{container}", "-o", tmp_path / f"again_{container}",
                   "--size", "16", "--lut-size", "8", "--lut-samples", "16")
        assert r.exit_code == 0, r.stderr
        assert invoke("sh", out / f"specular.{container}").exit_code == 0


def random_blocks(name, count):
    """Random blocks; for BC1 and BC3 with colour endpoint 0 above endpoint 1 (the 4-colour
    mode every decoder agrees on)."""
    fmt = FORMATS[name]
    blocks = RNG.integers(0, 256, (count, fmt.bytes), dtype=np.uint8)
    colour = {"bc1": 0, "bc3": 8}.get(name)
    if colour is not None:
        c = blocks[:, colour:colour + 4].copy().view("<u2")
        c0, c1 = np.maximum(c[:, 0], c[:, 1]), np.minimum(c[:, 0], c[:, 1])
        c0 = np.where(c0 == c1, c0 | 1, c0)
        c1 = np.where(c0 == c1, c1 & 0xFFFE, c1)
        blocks[:, colour:colour + 4] = np.stack([c0, c1], 1).astype("<u2").view(np.uint8)
    return blocks.tobytes()


@pytest.mark.parametrize("name", ["bc1", "bc3", "bc4", "bc5", "bc7"])
def test_8bit_block_formats_match_texture2ddecoder(name):
    texture2ddecoder = pytest.importorskip("texture2ddecoder")
    fmt = FORMATS[name]
    faces, n = 6, 16
    data = random_blocks(name, faces * (n // 4) ** 2)
    got = decode_blocks(data, fmt, (n, n), faces)
    assert got.shape == (faces, n, n, fmt.channels)
    decode = getattr(texture2ddecoder, f"decode_{name}")
    size = len(data) // faces
    for e in range(faces):
        bgra = np.frombuffer(decode(data[e * size:(e + 1) * size], n, n), np.uint8).reshape(n, n, 4)
        want = bgra[..., [2, 1, 0]][..., :min(3, fmt.channels)].astype(np.float64)
        diff = np.abs(got[e, ..., :min(3, fmt.channels)] * 255.0 - want)
        assert diff.max() <= 2.01, (name, e, diff.max())       # rounding of the interpolation


def test_a_bc7_cube_in_dds_and_ktx2_is_an_ldr_input(tmp_path):
    """An engine's LDR probe: BC7 cube faces decode to 0..1, then from sRGB to linear."""
    n = 8
    data = random_blocks("bc7", 6 * (n // 4) ** 2)
    fmt = FORMATS["bc7"]
    stored = decode_blocks(data, fmt, (n, n), 6)[..., :3]
    path = tmp_path / "probe.dds"
    path.write_bytes(dds.header(fmt, n, n, cube=True) + data)
    env = envbake.load_environment(path)
    assert env.kind == "cube" and env.transfer == "srgb"
    from envbake.lighting.colour import srgb_to_linear
    np.testing.assert_array_equal(env.pixels, srgb_to_linear(stored))
    np.testing.assert_array_equal(stored.reshape(6 * n, n, 3), oiio_top_level(path))
