"""The pixel formats envbake writes and reads, one table for every container: each with its
DXGI (DDS), D3DFMT (legacy DDS) and VkFormat (KTX2) codes, and the code that packs float
texels into its bytes and back.

| name       | texel or block                 | DXGI | D3DFMT | VkFormat                        |
|------------|--------------------------------|-----:|-------:|---------------------------------|
| rgba16f    | 4 x half, 8 bytes              |   10 |    113 |  97 R16G16B16A16_SFLOAT         |
| rgba32f    | 4 x float, 16 bytes            |    2 |    116 | 109 R32G32B32A32_SFLOAT         |
| r11g11b10f | packed unsigned floats, 4      |   26 |      - | 122 B10G11R11_UFLOAT_PACK32     |
| rgb9e5     | shared exponent, 4             |   67 |      - | 123 E5B9G9R9_UFLOAT_PACK32      |
| bc6h       | 4 x 4 block, 16 bytes          |   95 |      - | 143 BC6H_UFLOAT_BLOCK           |
| rg16f      | 2 x half, 4                    |   34 |    112 |  83 R16G16_SFLOAT               |
| rg32f      | 2 x float, 8                   |   16 |    115 | 103 R32G32_SFLOAT               |

(and, read only: rgb32f, r16f, r32f, and the block formats BC1-BC7 a cube map may hold: bc1
bc2 bc3 bc7 (RGBA, with _srgb variants), bc4 (R), bc5 (RG), bc6h_sf (signed BC6H), decoded
through OpenImageIO, bc6h.decode_blocks). R11G11B10F puts R in the low bits (DXGI and Vulkan
name the same layout from opposite ends). Packing never resamples; values are clamped into
the format first (ranges.py). `integer`: the format stores 8-bit-class LDR values (0..1),
which readers decode as sRGB unless told (docs/inputs-formats.md).
"""
from dataclasses import dataclass

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class PixelFormat:
    name: str
    channels: int        # channels stored (BC6H: R, G, B)
    bytes: int           # per texel, or per block for block-compressed formats
    block: int           # texels per block side: 1, or 4 for BC6H
    dxgi: int
    d3dfmt: int          # legacy DDS FourCC code, 0 where none exists
    vk: int              # VkFormat, 0 where KTX2 is not written
    type_size: int       # KTX2 typeSize: the size of the data type to endian-swap
    integer: bool = False   # LDR unsigned-normalised texels (the BC1-BC5, BC7 families)

    def surface_bytes(self, width, height):
        """Bytes of one width x height surface (whole 4 x 4 blocks for BC6H)."""
        if self.block == 1:
            return width * height * self.bytes
        return (-(-width // self.block)) * (-(-height // self.block)) * self.bytes


FORMATS = {f.name: f for f in (
    PixelFormat("rgba16f", 4, 8, 1, 10, 113, 97, 2),
    PixelFormat("rgba32f", 4, 16, 1, 2, 116, 109, 4),
    PixelFormat("r11g11b10f", 3, 4, 1, 26, 0, 122, 4),
    PixelFormat("rgb9e5", 3, 4, 1, 67, 0, 123, 4),
    PixelFormat("bc6h", 3, 16, 4, 95, 0, 143, 1),
    PixelFormat("rg16f", 2, 4, 1, 34, 112, 83, 2),
    PixelFormat("rg32f", 2, 8, 1, 16, 115, 103, 4),
    PixelFormat("rgb32f", 3, 12, 1, 6, 0, 106, 4),
    PixelFormat("r16f", 1, 2, 1, 54, 111, 76, 2),
    PixelFormat("r32f", 1, 4, 1, 41, 114, 100, 4),
    # read only: block formats (legacy FourCCs DXT1, DXT3, DXT5, ATI1, ATI2 as their codes)
    PixelFormat("bc1", 4, 8, 4, 71, 0x31545844, 133, 1, True),
    PixelFormat("bc1_srgb", 4, 8, 4, 72, 0, 134, 1, True),
    PixelFormat("bc2", 4, 16, 4, 74, 0x33545844, 135, 1, True),
    PixelFormat("bc2_srgb", 4, 16, 4, 75, 0, 136, 1, True),
    PixelFormat("bc3", 4, 16, 4, 77, 0x35545844, 137, 1, True),
    PixelFormat("bc3_srgb", 4, 16, 4, 78, 0, 138, 1, True),
    PixelFormat("bc4", 1, 8, 4, 80, 0x31495441, 139, 1, True),
    PixelFormat("bc5", 2, 16, 4, 83, 0x32495441, 141, 1, True),
    PixelFormat("bc6h_sf", 3, 16, 4, 96, 0, 144, 1),
    PixelFormat("bc7", 4, 16, 4, 98, 0, 145, 1, True),
    PixelFormat("bc7_srgb", 4, 16, 4, 99, 0, 146, 1, True),
)}
CUBE_FORMATS = ("rgba16f", "rgba32f", "r11g11b10f", "rgb9e5", "bc6h")
LUT_FORMATS = ("rg16f", "rg32f", "rgba16f", "rgba32f")
BY_DXGI = {f.dxgi: f for f in FORMATS.values()}
BY_D3DFMT = {f.d3dfmt: f for f in FORMATS.values() if f.d3dfmt}
BY_VK = {f.vk: f for f in FORMATS.values()}
BY_VK.update({131: FORMATS["bc1"], 132: FORMATS["bc1_srgb"]})   # BC1 RGB: the same blocks
DECODED_BY_OIIO = {name for name, f in FORMATS.items() if f.block > 1}


# --------------------------------------------------------------------------- packed floats

def _pack_small_float(v, mantissa_bits):
    """Unsigned float with a 5-bit exponent (bias 15) and `mantissa_bits` of mantissa, as in
    DXGI R11G11B10_FLOAT; round to nearest even, negatives to 0, overflow to the largest finite."""
    v = np.clip(np.nan_to_num(np.asarray(v, np.float64), nan=0.0), 0.0, None)
    M = mantissa_bits
    with np.errstate(divide="ignore"):
        e = np.maximum(np.floor(np.log2(np.where(v > 0, v, 1.0))), -14.0)
    q = np.rint(v / np.exp2(e - M))          # in [2^M, 2^(M+1)] for normals, [0, 2^M] denormals
    normal = v >= 2.0 ** -14
    # a carry out of the mantissa (q == 2^(M+1)) lands on the next exponent by itself
    bits = np.where(normal, (e + 15) * 2.0 ** M + q - 2.0 ** M, q)
    return np.minimum(bits, 30 * 2 ** M + 2 ** M - 1).astype(np.uint32)


def _unpack_small_float(bits, mantissa_bits):
    M = mantissa_bits
    bits = bits.astype(np.int64)
    e = bits >> M
    m = bits & ((1 << M) - 1)
    val = np.where(e == 0, m * 2.0 ** (-14 - M), (1.0 + m / 2.0 ** M) * np.exp2(e - 15.0))
    val = np.where(e == 31, np.where(m == 0, np.inf, np.nan), val)
    return val.astype(np.float32)


def pack_r11g11b10f(rgb):
    r = _pack_small_float(rgb[..., 0], 6)
    g = _pack_small_float(rgb[..., 1], 6)
    b = _pack_small_float(rgb[..., 2], 5)
    return r | (g << 11) | (b << 22)


def unpack_r11g11b10f(packed):
    p = packed.astype(np.uint32)
    return np.stack([_unpack_small_float(p & 0x7FF, 6), _unpack_small_float((p >> 11) & 0x7FF, 6),
                     _unpack_small_float((p >> 22) & 0x3FF, 5)], -1)


def pack_rgb9e5(rgb):
    """Shared-exponent packing as in the EXT_texture_shared_exponent specification."""
    N, B, EMAX = 9, 15, 31
    max_val = (2 ** N - 1) / 2 ** N * 2.0 ** (EMAX - B)
    c = np.clip(np.nan_to_num(np.asarray(rgb, np.float64), nan=0.0), 0.0, max_val)
    maxc = c.max(-1)
    with np.errstate(divide="ignore"):
        exp_shared = np.maximum(-B - 1, np.floor(np.log2(np.where(maxc > 0, maxc, 2.0 ** -30)))) + 1 + B
    denom = np.exp2(exp_shared - B - N)
    maxm = np.floor(maxc / denom + 0.5)
    bump = maxm == 2 ** N
    denom = np.where(bump, denom * 2, denom)
    exp_shared = np.where(bump, exp_shared + 1, exp_shared)
    m = np.floor(c / denom[..., None] + 0.5).astype(np.uint32)
    return m[..., 0] | (m[..., 1] << 9) | (m[..., 2] << 18) | (exp_shared.astype(np.uint32) << 27)


def unpack_rgb9e5(packed):
    p = packed.astype(np.uint32)
    scale = np.exp2((p >> 27).astype(np.float64) - 15 - 9)
    return np.stack([(p & 0x1FF) * scale, ((p >> 9) & 0x1FF) * scale, ((p >> 18) & 0x1FF) * scale],
                    -1).astype(np.float32)


def encode_surface(pixels, fmt, bc6h_quality="basic"):
    """Texels (h, w, C) float, already within the format's range -> the surface's bytes
    (missing channels 0, alpha 1)."""
    c = pixels.shape[-1]
    if fmt.name == "bc6h":
        from .bc6h import encode_bc6h
        return encode_bc6h(pixels, bc6h_quality)
    if fmt.block > 1:
        from ..errors import UsageError
        raise UsageError(f"{fmt.name}: envbake reads this block format but writes only bc6h")
    if fmt.name in ("r11g11b10f", "rgb9e5"):
        rgb = pixels[..., :3] if c >= 3 else np.concatenate(
            [pixels, np.zeros(pixels.shape[:-1] + (3 - c,), pixels.dtype)], -1)
        packed = pack_r11g11b10f(rgb) if fmt.name == "r11g11b10f" else pack_rgb9e5(rgb)
        return packed.astype("<u4").tobytes()
    out = np.zeros(pixels.shape[:-1] + (fmt.channels,), np.float32)
    k = min(c, fmt.channels)
    out[..., :k] = pixels[..., :k]
    if fmt.channels == 4 and c < 4:
        out[..., 3] = 1.0
    dtype = "<f2" if fmt.name.endswith("16f") else "<f4"
    return out.astype(dtype).tobytes()


def decode_surfaces(buf, fmt, shape, count, source="file"):
    """The bytes of `count` (h, w) surfaces one after another -> float32 (count, h, w, C)."""
    if fmt.block > 1:
        from .bc6h import decode_blocks
        return decode_blocks(buf, fmt, shape, count, source)
    size = fmt.surface_bytes(shape[1], shape[0])
    return np.stack([decode_surface(buf[e * size:(e + 1) * size], fmt, shape, source)
                     for e in range(count)])


def decode_surface(buf, fmt, shape, source="file"):
    """The bytes of one (h, w) surface -> float32 texels (h, w, C)."""
    if fmt.block > 1:
        return decode_surfaces(buf, fmt, shape, 1, source)[0]
    if fmt.name == "r11g11b10f":
        return unpack_r11g11b10f(np.frombuffer(buf, "<u4").reshape(shape))
    if fmt.name == "rgb9e5":
        return unpack_rgb9e5(np.frombuffer(buf, "<u4").reshape(shape))
    dtype = "<f2" if fmt.name.endswith("16f") else "<f4"
    with np.errstate(invalid="ignore"):       # a corrupt file's signalling NaNs become quiet ones
        return np.frombuffer(buf, dtype).reshape(shape + (fmt.channels,)).astype(np.float32) + 0
