"""The DDS header (Microsoft's DDS programming guide): the 4-byte magic, the 124-byte
DDS_HEADER and the 20-byte DDS_HEADER_DXT10, for dds.py's writer and the block decoder
(bc6h.py), which hands OpenImageIO a DDS of stacked surfaces."""
import struct

MAGIC = b"DDS "
DDSD_CAPS, DDSD_HEIGHT, DDSD_WIDTH, DDSD_PITCH = 0x1, 0x2, 0x4, 0x8
DDSD_PIXELFORMAT, DDSD_MIPMAPCOUNT = 0x1000, 0x20000
DDPF_FOURCC = 0x4
DDSCAPS_COMPLEX, DDSCAPS_TEXTURE, DDSCAPS_MIPMAP = 0x8, 0x1000, 0x400000
DDSCAPS2_CUBEMAP, DDSCAPS2_CUBEMAP_ALLFACES = 0x200, 0xFC00
D3D10_RESOURCE_DIMENSION_TEXTURE2D = 3
D3D10_RESOURCE_MISC_TEXTURECUBE = 0x4
DDSD_LINEARSIZE = 0x80000


def header(fmt, width, height, mips=1, cube=False, array_size=1, legacy=False):
    """The magic, DDS_HEADER and (unless legacy) DDS_HEADER_DXT10 of a texture."""
    flags = DDSD_CAPS | DDSD_HEIGHT | DDSD_WIDTH | DDSD_PIXELFORMAT
    if fmt.block > 1:              # block-compressed: the top level's size in bytes
        flags |= DDSD_LINEARSIZE
        pitch = fmt.surface_bytes(width, height)
    else:
        flags |= DDSD_PITCH
        pitch = width * fmt.bytes
    caps = DDSCAPS_TEXTURE
    if mips > 1:
        flags |= DDSD_MIPMAPCOUNT
        caps |= DDSCAPS_COMPLEX | DDSCAPS_MIPMAP
    caps2 = 0
    if cube:
        caps |= DDSCAPS_COMPLEX
        caps2 = DDSCAPS2_CUBEMAP | DDSCAPS2_CUBEMAP_ALLFACES
    fourcc = struct.pack("<I", fmt.d3dfmt) if legacy else b"DX10"
    pixel_format = struct.pack("<II4s5I", 32, DDPF_FOURCC, fourcc, 0, 0, 0, 0, 0)
    out = MAGIC + struct.pack("<7I44s32s5I", 124, flags, height, width, pitch, 0, mips,
                              b"\0" * 44, pixel_format, caps, caps2, 0, 0, 0)
    if not legacy:
        out += struct.pack("<5I", fmt.dxgi, D3D10_RESOURCE_DIMENSION_TEXTURE2D,
                           D3D10_RESOURCE_MISC_TEXTURECUBE if cube else 0, array_size, 0)
    return out
