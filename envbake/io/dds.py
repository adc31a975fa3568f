"""A small DDS reader and writer for the float formats envbake uses (OpenImageIO has none).

Layout in the file (Microsoft's DDS programming guide): the 4-byte magic, the 124-byte
DDS_HEADER, the 20-byte DDS_HEADER_DXT10 when the pixel format's FourCC is 'DX10', then the
surfaces: for each array element (cube), for each face, every mip level from largest down.
This module packs and unpacks bytes only; it never resamples.
"""
import struct
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, UsageError
from .limits import check_dimensions
from .ranges import fit_levels

MAGIC = b"DDS "
DDSD_CAPS, DDSD_HEIGHT, DDSD_WIDTH, DDSD_PITCH = 0x1, 0x2, 0x4, 0x8
DDSD_PIXELFORMAT, DDSD_MIPMAPCOUNT = 0x1000, 0x20000
DDPF_FOURCC = 0x4
DDSCAPS_COMPLEX, DDSCAPS_TEXTURE, DDSCAPS_MIPMAP = 0x8, 0x1000, 0x400000
DDSCAPS2_CUBEMAP, DDSCAPS2_CUBEMAP_ALLFACES = 0x200, 0xFC00
D3D10_RESOURCE_DIMENSION_TEXTURE2D = 3
D3D10_RESOURCE_MISC_TEXTURECUBE = 0x4
MAX_ARRAY = 2048                    # D3D11's largest texture array


@dataclass(frozen=True)
class Format:
    name: str
    dxgi: int
    legacy: int          # D3DFMT code written as the FourCC, 0 where none exists
    channels: int
    bytes_per_texel: int


FORMATS = {f.name: f for f in (
    Format("rgba16f", 10, 113, 4, 8),     # DXGI_FORMAT_R16G16B16A16_FLOAT / D3DFMT_A16B16G16R16F
    Format("rgba32f", 2, 116, 4, 16),     # R32G32B32A32_FLOAT / D3DFMT_A32B32G32R32F
    Format("rgb32f", 6, 0, 3, 12),        # R32G32B32_FLOAT (read only)
    Format("r11g11b10f", 26, 0, 3, 4),    # R11G11B10_FLOAT
    Format("rgb9e5", 67, 0, 3, 4),        # R9G9B9E5_SHAREDEXP
    Format("rg16f", 34, 112, 2, 4),       # R16G16_FLOAT / D3DFMT_G16R16F
    Format("rg32f", 16, 115, 2, 8),       # R32G32_FLOAT / D3DFMT_G32R32F
    Format("r16f", 54, 111, 1, 2),        # R16_FLOAT / D3DFMT_R16F
    Format("r32f", 41, 114, 1, 4),        # R32_FLOAT / D3DFMT_R32F
)}
WRITABLE_CUBE = ("rgba16f", "rgba32f", "r11g11b10f", "rgb9e5")
WRITABLE_LUT = ("rg16f", "rg32f")
_BY_DXGI = {f.dxgi: f for f in FORMATS.values()}
_BY_LEGACY = {f.legacy: f for f in FORMATS.values() if f.legacy}

# names of formats we recognise but do not read, for the error message
_DXGI_NAMES = {
    28: "R8G8B8A8_UNORM", 29: "R8G8B8A8_UNORM_SRGB", 87: "B8G8R8A8_UNORM", 24: "R10G10B10A2_UNORM",
    71: "BC1_UNORM", 72: "BC1_UNORM_SRGB", 74: "BC2_UNORM", 77: "BC3_UNORM", 80: "BC4_UNORM",
    83: "BC5_UNORM", 95: "BC6H_UF16", 96: "BC6H_SF16", 98: "BC7_UNORM", 99: "BC7_UNORM_SRGB",
    11: "R16G16B16A16_UNORM", 13: "R16G16B16A16_SNORM",
}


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


def _encode(pixels, fmt):
    """Texels (..., C) float -> bytes of format fmt (missing channels: 0, alpha: 1)."""
    c = pixels.shape[-1]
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


def _decode(buf, fmt, shape):
    if fmt.name == "r11g11b10f":
        return unpack_r11g11b10f(np.frombuffer(buf, "<u4").reshape(shape))
    if fmt.name == "rgb9e5":
        return unpack_rgb9e5(np.frombuffer(buf, "<u4").reshape(shape))
    dtype = "<f2" if fmt.name.endswith("16f") else "<f4"
    with np.errstate(invalid="ignore"):       # a corrupt file's signalling NaNs become quiet ones
        return np.frombuffer(buf, dtype).reshape(shape + (fmt.channels,)).astype(np.float32) + 0


# --------------------------------------------------------------------------- files

@dataclass
class DDSImage:
    """A decoded DDS: levels[m] has shape (elements, h, w, C) with elements = 6 * array_size
    for cube maps (cube-major, faces in order +X -X +Y -Y +Z -Z), else array_size."""
    format: str
    cube: bool
    array_size: int
    levels: list = field(default_factory=list)
    legacy_header: bool = False

    @property
    def width(self):
        return self.levels[0].shape[2]

    @property
    def height(self):
        return self.levels[0].shape[1]


def encode_dds(levels, format="rgba16f", cube=False, legacy=False, target="DDS file"):
    """Bytes of a DDS file. levels[m]: (elements, h, w, C) float, elements = 6 * cubes if cube.
    Values beyond the format's range are clamped (one warning naming `target`)."""
    if format not in FORMATS:
        raise UsageError(f"unknown DDS format {format!r}; use one of {', '.join(FORMATS)}")
    fmt = FORMATS[format]
    elements, height, width = levels[0].shape[:3]
    if cube and elements % 6:
        raise UsageError("a cube map needs six faces per cube")
    array_size = elements // 6 if cube else elements
    if legacy and not fmt.legacy:
        raise UsageError(f"the legacy DDS header has no D3DFMT code for {format}; "
                         "use --dds-header dx10")
    if legacy and array_size > 1:
        raise UsageError("the legacy DDS header cannot hold an array; use --dds-header dx10")
    mips = len(levels)
    levels = fit_levels(levels, format, target)
    for m, lv in enumerate(levels):
        want = (elements, max(1, height >> m), max(1, width >> m))
        if lv.shape[:3] != want:
            raise UsageError(f"DDS mip level {m} has shape {lv.shape[:3]}, expected {want}")
    flags = DDSD_CAPS | DDSD_HEIGHT | DDSD_WIDTH | DDSD_PIXELFORMAT | DDSD_PITCH
    caps = DDSCAPS_TEXTURE
    if mips > 1:
        flags |= DDSD_MIPMAPCOUNT
        caps |= DDSCAPS_COMPLEX | DDSCAPS_MIPMAP
    caps2 = 0
    if cube:
        caps |= DDSCAPS_COMPLEX
        caps2 = DDSCAPS2_CUBEMAP | DDSCAPS2_CUBEMAP_ALLFACES
    pitch = width * fmt.bytes_per_texel
    fourcc = struct.pack("<I", fmt.legacy) if legacy else b"DX10"
    pixel_format = struct.pack("<II4s5I", 32, DDPF_FOURCC, fourcc, 0, 0, 0, 0, 0)
    header = struct.pack("<7I44s32s5I", 124, flags, height, width, pitch, 0, mips, b"\0" * 44,
                         pixel_format, caps, caps2, 0, 0, 0)
    parts = [MAGIC, header]
    if not legacy:
        parts.append(struct.pack("<5I", fmt.dxgi, D3D10_RESOURCE_DIMENSION_TEXTURE2D,
                                 D3D10_RESOURCE_MISC_TEXTURECUBE if cube else 0, array_size, 0))
    for e in range(elements):
        for lv in levels:
            parts.append(_encode(lv[e], fmt))
    return b"".join(parts)


def decode_dds(data, source="DDS file"):
    """Parse DDS bytes into a DDSImage; InputError naming the problem for anything else."""
    if len(data) < 128 or data[:4] != MAGIC:
        raise InputError(f"{source}: not a DDS file (no 'DDS ' magic)")
    (size, flags, height, width, _pitch, depth, mips, _r, pf, caps, caps2) = struct.unpack(
        "<7I44s32s2I", data[4:124 + 4 - 12])
    if size != 124:
        raise InputError(f"{source}: DDS header size is {size}, not 124")
    pf_size, pf_flags, fourcc = struct.unpack("<II4s", pf[:12])
    mips = max(1, mips if flags & DDSD_MIPMAPCOUNT or mips else 1)
    offset = 128
    legacy = True
    cube = bool(caps2 & DDSCAPS2_CUBEMAP)
    array_size = 1
    if not pf_flags & DDPF_FOURCC:
        raise InputError(f"{source}: uncompressed DDS with RGB bit masks is not supported; "
                         "envbake reads float DDS files (rgba16f, rgba32f, r11g11b10f, rgb9e5, ...)")
    if fourcc == b"DX10":
        if len(data) < 148:
            raise InputError(f"{source}: truncated DDS (DX10 header missing)")
        dxgi, dim, misc, array_size, _ = struct.unpack("<5I", data[128:148])
        offset = 148
        legacy = False
        cube = cube or bool(misc & D3D10_RESOURCE_MISC_TEXTURECUBE)
        if dim != D3D10_RESOURCE_DIMENSION_TEXTURE2D:
            raise InputError(f"{source}: DDS resource dimension {dim} is not a 2D texture")
        fmt = _BY_DXGI.get(dxgi)
        if fmt is None:
            name = _DXGI_NAMES.get(dxgi, "unknown")
            raise InputError(f"{source}: DDS format DXGI {dxgi} ({name}) is not supported; "
                             f"envbake reads {', '.join(FORMATS)}")
        array_size = max(1, array_size)
    else:
        code = struct.unpack("<I", fourcc)[0]
        fmt = _BY_LEGACY.get(code)
        if fmt is None:
            shown = fourcc.decode("latin-1") if fourcc.isalnum() else str(code)
            raise InputError(f"{source}: DDS format {shown!r} (legacy FourCC) is not supported; "
                             "envbake reads the float D3DFMT codes 111-116 and DX10 float formats")
    if depth > 1 and not cube:
        raise InputError(f"{source}: volume DDS textures are not supported")
    if cube and (caps2 & DDSCAPS2_CUBEMAP_ALLFACES) != DDSCAPS2_CUBEMAP_ALLFACES and legacy:
        raise InputError(f"{source}: DDS cube map without all six faces is not supported")
    check_dimensions(source, width, height)
    if cube and width != height:
        raise InputError(f"{source}: DDS cube map faces are {width}x{height}, not square")
    most = max(width, height).bit_length()
    if mips > most:
        raise InputError(f"{source}: the DDS header claims {mips} mip levels; a {width}x{height} "
                         f"texture has at most {most}")
    if array_size > MAX_ARRAY:
        raise InputError(f"{source}: the DDS header claims an array of {array_size}; "
                         f"envbake reads at most {MAX_ARRAY} elements")
    elements = array_size * (6 if cube else 1)
    shapes = [(max(1, height >> m), max(1, width >> m)) for m in range(mips)]
    sizes = [h * w * fmt.bytes_per_texel for h, w in shapes]
    need = offset + elements * sum(sizes)
    if len(data) < need:
        raise InputError(f"{source}: truncated DDS: {len(data)} bytes, the header promises {need}")
    levels = [np.empty((elements, h, w, fmt.channels), np.float32) for h, w in shapes]
    pos = offset
    for e in range(elements):
        for m, (shape, nbytes) in enumerate(zip(shapes, sizes)):
            levels[m][e] = _decode(data[pos:pos + nbytes], fmt, shape)
            pos += nbytes
    return DDSImage(format=fmt.name, cube=cube, array_size=array_size, levels=levels,
                    legacy_header=legacy)


def read_dds(path):
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror}") from None
    return decode_dds(data, str(path))
