"""A small DDS reader and writer for the formats envbake uses (OpenImageIO reads DDS but
writes none, reads only the top level of a compressed cube map, and decodes no float DDS but
BC6H; its block decoder is what decode_surfaces uses for BC1-BC7).

Layout in the file (Microsoft's DDS programming guide): the 4-byte magic, the 124-byte
DDS_HEADER, the 20-byte DDS_HEADER_DXT10 when the pixel format's FourCC is 'DX10', then the
surfaces: for each array element (cube), for each face, every mip level from largest down.
This module packs and unpacks bytes only; it never resamples.
"""
import struct
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, UsageError
from .dds_header import (D3D10_RESOURCE_DIMENSION_TEXTURE2D, D3D10_RESOURCE_MISC_TEXTURECUBE,
                         DDPF_FOURCC, DDSCAPS2_CUBEMAP, DDSCAPS2_CUBEMAP_ALLFACES,
                         DDSD_MIPMAPCOUNT, MAGIC, header)
from .files import read_bytes
from .formats import BY_D3DFMT, BY_DXGI, FORMATS, decode_surfaces, encode_surface
from .limits import check_dimensions
from .ranges import fit_levels

MAX_ARRAY = 2048                    # D3D11's largest texture array


# names of formats we recognise but do not read, for the error message
_DXGI_NAMES = {
    28: "R8G8B8A8_UNORM", 29: "R8G8B8A8_UNORM_SRGB", 87: "B8G8R8A8_UNORM", 24: "R10G10B10A2_UNORM",
    81: "BC4_SNORM", 84: "BC5_SNORM",
    11: "R16G16B16A16_UNORM", 13: "R16G16B16A16_SNORM",
}


# --------------------------------------------------------------------------- files

@dataclass
class DDSImage:
    """A decoded DDS: levels[m] has shape (elements, h, w, C) with elements = 6 * array_size
    for cube maps (cube-major, faces in order +X -X +Y -Y +Z -Z), else array_size. A BC6H file
    read without decoding has `levels` empty and its sizes in `level_sizes`."""
    format: str
    cube: bool
    array_size: int
    width: int
    height: int
    level_sizes: list                # [(h, w)] per mip level
    levels: list = field(default_factory=list)
    legacy_header: bool = False


def encode_dds(levels, format="rgba16f", cube=False, legacy=False, target="DDS file",
               bc6h_quality="basic"):
    """Bytes of a DDS file. levels[m]: (elements, h, w, C) float, elements = 6 * cubes if cube.
    Values beyond the format's range are clamped (one warning naming `target`)."""
    if format not in FORMATS:
        raise UsageError(f"unknown DDS format {format!r}; use one of {', '.join(FORMATS)}")
    fmt = FORMATS[format]
    elements, height, width = levels[0].shape[:3]
    if cube and elements % 6:
        raise UsageError("a cube map needs six faces per cube")
    array_size = elements // 6 if cube else elements
    if legacy and not fmt.d3dfmt:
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
    parts = [header(fmt, width, height, mips, cube, array_size, legacy)]
    for e in range(elements):
        for lv in levels:
            parts.append(encode_surface(lv[e], fmt, bc6h_quality))
    return b"".join(parts)


def decode_dds(data, source="DDS file", decode=True):
    """Parse DDS bytes into a DDSImage; InputError naming the problem for anything else.
    decode=False checks the header and the data's length and leaves `levels` empty
    (decode=None: the same as True; every format envbake reads is decoded, BC1-BC7 through
    OpenImageIO)."""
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
        fmt = BY_DXGI.get(dxgi)
        if fmt is None:
            name = _DXGI_NAMES.get(dxgi, "unknown")
            raise InputError(f"{source}: DDS format DXGI {dxgi} ({name}) is not supported; "
                             f"envbake reads {', '.join(FORMATS)}")
        array_size = max(1, array_size)
    else:
        code = struct.unpack("<I", fourcc)[0]
        fmt = BY_D3DFMT.get(code)
        if fmt is None:
            shown = fourcc.decode("latin-1") if fourcc.isalnum() else str(code)
            raise InputError(f"{source}: DDS format {shown!r} (legacy FourCC) is not supported; "
                             "envbake reads the float D3DFMT codes 111-116 and DX10 formats")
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
    sizes = [fmt.surface_bytes(w, h) for h, w in shapes]
    need = offset + elements * sum(sizes)
    if len(data) < need:
        raise InputError(f"{source}: truncated DDS: {len(data)} bytes, the header promises {need}")
    image = DDSImage(format=fmt.name, cube=cube, array_size=array_size, width=width,
                     height=height, level_sizes=shapes, legacy_header=legacy)
    if decode is False:
        return image
    # face-major in the file (element 0's whole chain, then element 1's); decoded per level
    starts = [offset + e * sum(sizes) + sum(sizes[:m]) for e in range(elements)
              for m in range(len(sizes))]
    image.levels = [decode_surfaces(b"".join(data[starts[e * len(sizes) + m]:
                                                  starts[e * len(sizes) + m] + sizes[m]]
                                             for e in range(elements)),
                                    fmt, shape, elements, source)
                    for m, shape in enumerate(shapes)]
    return image


def read_dds(path, decode=True):
    return decode_dds(read_bytes(path), str(path), decode)
