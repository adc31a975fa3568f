import subprocess

import numpy as np
import pytest

from envbake.io import dds, formats
from envbake.errors import InputError, UsageError

from conftest import nvddsinfo


def _cube_chain(n=8, levels=4, cubes=1, channels=4, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(0, 100, (6 * cubes, max(1, n >> m), max(1, n >> m), channels)).astype(np.float32)
            for m in range(levels)]


@pytest.mark.parametrize("legacy", [False, True])
@pytest.mark.parametrize("fmt", ["rgba16f", "rgba32f"])
def test_float_round_trip_bit_exact(fmt, legacy):
    levels = _cube_chain()
    img = dds.decode_dds(dds.encode_dds(levels, fmt, cube=True, legacy=legacy))
    assert img.cube and img.array_size == 1 and img.format == fmt and img.legacy_header == legacy
    dtype = np.float16 if fmt == "rgba16f" else np.float32
    for a, b in zip(levels, img.levels):
        np.testing.assert_array_equal(b, a.astype(dtype).astype(np.float32))


@pytest.mark.parametrize("fmt,rel", [("r11g11b10f", 2 ** -6), ("rgb9e5", 2 ** -8)])
def test_packed_round_trip_within_precision(fmt, rel):
    levels = _cube_chain(channels=3)
    img = dds.decode_dds(dds.encode_dds(levels, fmt, cube=True))
    for a, b in zip(levels, img.levels):
        if fmt == "rgb9e5":     # shared exponent: error relative to the texel's largest channel
            tol = rel * a.max(-1, keepdims=True)
            assert (np.abs(b - a) <= tol).all()
        else:
            np.testing.assert_allclose(b, a, rtol=rel)
    # decoding what we encoded is idempotent: encode(decode(x)) == x
    again = dds.decode_dds(dds.encode_dds(img.levels, fmt, cube=True))
    for a, b in zip(img.levels, again.levels):
        np.testing.assert_array_equal(a, b)


def test_packed_formats_special_values():
    v = np.array([[0, 0, 0], [1, 2, 0.5], [65024, 1e9, 6.1e-5], [-3, 1e-9, 3.0e-7]], np.float32)
    out = formats.unpack_r11g11b10f(formats.pack_r11g11b10f(v))
    np.testing.assert_array_equal(out[0], 0)
    np.testing.assert_array_equal(out[1], [1, 2, 0.5])
    assert out[2, 0] == 65024 and out[2, 1] == 65024 and out[2, 2] == pytest.approx(6.1e-5, rel=2 ** -5)
    assert out[3, 0] == 0 and out[3, 1] == 0
    e = formats.unpack_rgb9e5(formats.pack_rgb9e5(v))
    np.testing.assert_array_equal(e[1], [1, 2, 0.5])
    assert e[2, 1] == 65408


def test_cube_array_is_cube_major_and_lut_formats():
    levels = _cube_chain(cubes=3)
    img = dds.decode_dds(dds.encode_dds(levels, "rgba32f", cube=True))
    assert img.array_size == 3 and img.levels[0].shape == (18, 8, 8, 4)
    for a, b in zip(levels, img.levels):
        np.testing.assert_array_equal(a, b)
    lut = np.random.default_rng(1).uniform(0, 1, (1, 16, 16, 2)).astype(np.float32)
    for fmt in ("rg16f", "rg32f"):
        img = dds.decode_dds(dds.encode_dds([lut], fmt))
        assert not img.cube and img.levels[0].shape == (1, 16, 16, 2)


def test_legacy_header_refuses_what_it_cannot_say():
    with pytest.raises(UsageError, match="no D3DFMT code"):
        dds.encode_dds(_cube_chain(channels=3), "rgb9e5", cube=True, legacy=True)
    with pytest.raises(UsageError, match="array"):
        dds.encode_dds(_cube_chain(cubes=2), "rgba16f", cube=True, legacy=True)


def test_reader_names_unsupported_formats_and_truncation():
    data = bytearray(dds.encode_dds(_cube_chain(), "rgba16f", cube=True))
    with pytest.raises(InputError, match="truncated"):
        dds.decode_dds(bytes(data[:-10]), "x.dds")
    data[128:132] = (28).to_bytes(4, "little")       # R8G8B8A8_UNORM: not read
    with pytest.raises(InputError, match=r"DXGI 28 \(R8G8B8A8_UNORM\)"):
        dds.decode_dds(bytes(data), "x.dds")
    with pytest.raises(InputError, match="not a DDS"):
        dds.decode_dds(b"hello" * 40, "x.dds")


@pytest.mark.parametrize("fmt,cube,legacy,cubes", [
    ("rgba16f", True, False, 1), ("rgba32f", True, False, 1), ("r11g11b10f", True, False, 1),
    ("rgb9e5", True, False, 1), ("rgba16f", True, True, 1), ("rgba32f", True, True, 1),
    ("rgba16f", True, False, 2), ("rg16f", False, False, 1), ("rg32f", False, True, 1),
])
def test_independent_reader_accepts_what_we_write(tmp_path, fmt, cube, legacy, cubes):
    exe = nvddsinfo()
    channels = 2 if fmt.startswith("rg1") or fmt.startswith("rg3") else 4
    levels = _cube_chain(cubes=cubes, channels=channels) if cube else \
        [np.ones((1, 16 >> m, 16 >> m, channels), np.float32) for m in range(3)]
    path = tmp_path / "t.dds"
    path.write_bytes(dds.encode_dds(levels, fmt, cube=cube, legacy=legacy))
    out = subprocess.run([exe, str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert f"Mipmap count: {len(levels)}" in out.stdout
    assert f"Width: {levels[0].shape[2]}" in out.stdout
    if cube:
        assert "DDSCAPS2_CUBEMAP_ALL_FACES" in out.stdout
    if not legacy:
        assert f"DXGI Format: {dds.FORMATS[fmt].dxgi} " in out.stdout
        assert f"Array size: {cubes}" in out.stdout
