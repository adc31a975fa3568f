"""A small KTX 2.0 writer and reader (Khronos KTX 2.0 specification; its Data Format
Descriptors per the Khronos Data Format Specification 1.3, as KTX-Software's dfdutils makes
them). No PyPI package writes KTX2 without libktx.

File layout, all little-endian:

    identifier       AB 4B 54 58 20 32 30 BB 0D 0A 1A 0A  ("«KTX 20»\\r\\n\\x1A\\n")
    header           vkFormat, typeSize, pixelWidth, pixelHeight, pixelDepth (0),
                     layerCount (0 unless an array), faceCount (6 or 1), levelCount,
                     supercompressionScheme (0, or 2: Zstandard)                9 x uint32
    index            dfdByteOffset, dfdByteLength, kvdByteOffset, kvdByteLength (uint32),
                     sgdByteOffset, sgdByteLength (uint64, 0: no global data)
    level index      per level, level 0 first: byteOffset, byteLength,
                     uncompressedByteLength                                   3 x uint64
    DFD              dfdTotalSize, then one basic descriptor block (below)
    key/value data   per pair, sorted by key: uint32 length, key\\0value\\0, padding to 4
    level data       the smallest level first, each aligned to lcm(texel block bytes, 4):
                     for each layer, for each face (+X -X +Y -Y +Z -Z), its rows top first

Zstandard supercompression (scheme 2, KTX 2.0 section 3.12.3) compresses each level's bytes
as one Zstandard frame; then levels are byte aligned, byteLength is the frame's length and
the DFD's bytesPlane0 is 0 (sections 3.10.1, 4.1). The frames come from PyPI `zstandard`.

Basic descriptor block: vendorId 0 | descriptorType 0, versionNumber 2 | blockSize,
colorModel (RGBSDA 1, BC6H 133) | primaries | transfer (linear 1) | flags (0),
texelBlockDimension - 1 (0,0,0,0 or 3,3,0,0), bytesPlane0..7, then 16 bytes per sample:
bitOffset | (bitLength - 1) << 16 | channelType << 24 (channel id + FLOAT 0x80, SIGNED 0x40,
EXPONENT 0x20), samplePosition (0), sampleLower, sampleUpper.

Faces are stored as the DDS stores them (the OpenGL / Vulkan cube table of SPEC.md, row 0 of
a face first); KTXorientation "rd" says so. Only bytes are packed here.
"""
import math
import struct
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, UsageError
from .files import read_bytes
from .formats import BY_VK, FORMATS, decode_surfaces, encode_surface
from .limits import check_dimensions
from .ranges import fit_levels

IDENTIFIER = b"\xabKTX 20\xbb\r\n\x1a\n"
HEADER = struct.Struct("<9I4I2Q")               # 9 header fields, the index
LEVEL = struct.Struct("<3Q")
MODEL_RGBSDA, MODEL_BC6H = 1, 133
# KHR_DF_MODEL_BC1A .. BC7 of the read-only block formats (KTX 2.0 / Khronos Data Format)
BLOCK_MODELS = {"bc1": 128, "bc1_srgb": 128, "bc2": 129, "bc2_srgb": 129, "bc3": 130,
                "bc3_srgb": 130, "bc4": 131, "bc5": 132, "bc6h": 133, "bc6h_sf": 133,
                "bc7": 134, "bc7_srgb": 134}
TRANSFER_LINEAR = 1
FLOAT, SIGNED, EXPONENT = 0x80, 0x40, 0x20
ALPHA = 15
ONE, MINUS_ONE = 0x3F800000, 0xBF800000          # 1.0f and -1.0f as bits
MAX_LAYERS = 2048
# colour-science names of RGB spaces -> KHR_DF_PRIMARIES
PRIMARIES = {"sRGB": 1, "ITU-R BT.709": 1, "ITU-R BT.2020": 4, "ACES2065-1": 6, "ACEScg": 7,
             "ACEScc": 7, "ACEScct": 7, "Display P3": 10, "P3-D65": 10, "Adobe RGB (1998)": 11}


def _sample(bit_offset, bits, channel, lower, upper):
    return struct.pack("<I4BII", bit_offset | (bits - 1) << 16 | channel << 24, 0, 0, 0, 0, lower, upper)


def _samples(fmt):
    """The samples of a format's descriptor block, as dfdutils writes them."""
    if fmt.name == "bc6h":
        return [_sample(0, 128, FLOAT, 0, ONE)]
    if fmt.block > 1:                       # read only (its samples are not compared)
        return [_sample(0, 8 * fmt.bytes, 0, 0, 0xFFFFFFFF)]
    if fmt.name == "r11g11b10f":
        return [_sample(o, b, c | FLOAT, 0, ONE) for o, b, c in ((0, 11, 0), (11, 11, 1), (22, 10, 2))]
    if fmt.name == "rgb9e5":
        out = []
        for c in range(3):
            out += [_sample(9 * c, 9, c, 0, 8448), _sample(27, 5, c | EXPONENT, 15, 31)]
        return out
    bits = 8 * fmt.bytes // fmt.channels                    # unsigned-less: SFLOAT formats
    return [_sample(bits * c, bits, (ALPHA if c == 3 else c) | FLOAT | SIGNED, MINUS_ONE, ONE)
            for c in range(fmt.channels)]


def data_format_descriptor(fmt, primaries=1, supercompressed=False):
    """dfdTotalSize and the basic descriptor block of `fmt` (bytesPlane0 = 0 when the levels
    are supercompressed)."""
    samples = _samples(fmt)
    block_size = 24 + 16 * len(samples)
    model = BLOCK_MODELS[fmt.name] if fmt.block > 1 else MODEL_RGBSDA
    dims = (fmt.block - 1, fmt.block - 1, 0, 0)
    block = struct.pack("<HHHH4B4B8B", 0, 0, 2, block_size, model, primaries, TRANSFER_LINEAR, 0,
                        *dims, 0 if supercompressed else fmt.bytes, 0, 0, 0, 0, 0, 0, 0)
    block += b"".join(samples)
    return struct.pack("<I", 4 + block_size) + block


def _layout(dfd):
    """What of a descriptor fixes the texel layout: colour model, texel block, bytesPlane0
    (0 when the levels are supercompressed) and each sample's bit offset, bit length and
    channel type (not primaries, transfer, flags or the sample bounds)."""
    if len(dfd) < 28:
        return None
    total, block_size = struct.unpack_from("<I", dfd)[0], struct.unpack_from("<H", dfd, 10)[0]
    count = (block_size - 24) // 16
    if total != len(dfd) or block_size != 24 + 16 * count or len(dfd) < 4 + block_size:
        return None
    samples = tuple(struct.unpack_from("<I", dfd, 28 + 16 * k)[0] for k in range(count))
    return dfd[12], dfd[16:20], dfd[20], samples


def _key_values(pairs):
    out = b""
    for key in sorted(pairs):
        value = pairs[key]
        payload = key.encode() + b"\0" + (value if isinstance(value, bytes) else str(value).encode() + b"\0")
        out += struct.pack("<I", len(payload)) + payload + b"\0" * (-len(payload) % 4)
    return out


SUPERCOMPRESSION = {None: 0, "zstd": 2}
ZSTD_LEVEL = 19


def encode_ktx2(levels, format="rgba16f", cube=False, array=False, key_values=None,
                target="KTX2 file", bc6h_quality="basic", primaries=1, supercompress=None):
    """Bytes of a KTX2 file. levels[m]: (elements, h, w, C) float with elements = 6 * layers
    for cube maps (cube-major) or layers for 2D; array: write layerCount = layers (else 0,
    which needs one layer). key_values: str -> str, besides KTXorientation and KTXwriter.
    supercompress: None or "zstd" (each level one Zstandard frame)."""
    if supercompress not in SUPERCOMPRESSION:
        raise UsageError(f"--supercompress {supercompress}: use zstd")
    if format not in FORMATS or not FORMATS[format].vk:
        raise UsageError(f"unknown KTX2 format {format!r}")
    fmt = FORMATS[format]
    faces = 6 if cube else 1
    elements, height, width = levels[0].shape[:3]
    if elements % faces or (not array and elements != faces):
        raise UsageError(f"{target}: {elements} surfaces per level do not make "
                         f"{'an array of ' if array else 'one '}{'cube' if cube else '2D texture'}")
    layers = elements // faces
    levels = fit_levels(levels, format, target)
    data = [b"".join(encode_surface(lv[e], fmt, bc6h_quality) for e in range(elements)) for lv in levels]
    raw_lengths = [len(d) for d in data]
    if supercompress == "zstd":
        import zstandard
        compressor = zstandard.ZstdCompressor(level=ZSTD_LEVEL, write_content_size=True)
        data = [compressor.compress(d) for d in data]
    pairs = {"KTXorientation": "rd", **(key_values or {})}
    from .._version import __version__
    pairs["KTXwriter"] = f"envbake {__version__}"
    dfd = data_format_descriptor(fmt, primaries, supercompressed=bool(supercompress))
    kvd = _key_values(pairs)
    dfd_offset = len(IDENTIFIER) + HEADER.size + LEVEL.size * len(levels)
    kvd_offset = dfd_offset + len(dfd)
    pos = kvd_offset + len(kvd)
    align = 1 if supercompress else math.lcm(fmt.bytes, 4)          # texel block bytes and 4
    offsets = [0] * len(levels)
    body = b""
    for m in reversed(range(len(levels))):                            # the smallest level first
        pad = -(pos + len(body)) % align
        body += b"\0" * pad
        offsets[m] = pos + len(body)
        body += data[m]
    header = HEADER.pack(fmt.vk, fmt.type_size, width, height, 0, layers if array else 0, faces,
                         len(levels), SUPERCOMPRESSION[supercompress], dfd_offset, len(dfd),
                         kvd_offset, len(kvd), 0, 0)
    index = b"".join(LEVEL.pack(offsets[m], len(data[m]), raw_lengths[m]) for m in range(len(levels)))
    return IDENTIFIER + header + index + dfd + kvd + body


@dataclass
class KTX2Image:
    """A read KTX2: levels[m] (elements, h, w, C) as for DDSImage (empty if not decoded)."""
    format: str
    cube: bool
    layers: int              # layerCount as stored (0: not an array)
    width: int
    height: int
    level_sizes: list
    key_values: dict
    dfd: bytes
    levels: list = field(default_factory=list)
    supercompression: str = None             # None or "zstd"


def _text(value):
    return value[:-1].decode("utf-8", "replace") if value.endswith(b"\0") else value.hex()


def decode_ktx2(data, source="KTX2 file", decode=True):
    """Parse KTX2 bytes; InputError naming what was found for anything envbake does not read:
    another identifier, supercompression, a vkFormat outside its formats, a DFD that does not
    match the vkFormat, a truncated level. decode: False leaves `levels` empty (None: True;
    BC1-BC7 decode through OpenImageIO)."""
    if len(data) < len(IDENTIFIER) + HEADER.size or data[:12] != IDENTIFIER:
        raise InputError(f"{source}: not a KTX2 file (no KTX 2.0 identifier)")
    (vk, _type_size, width, height, depth, layers, faces, level_count, scheme, dfd_offset,
     dfd_length, kvd_offset, kvd_length, _sgd_offset, _sgd_length) = HEADER.unpack_from(data, 12)
    if scheme not in (0, 2):
        name = {1: "BasisLZ", 3: "ZLIB"}.get(scheme, f"scheme {scheme}")
        raise InputError(f"{source}: KTX2 supercompression ({name}) is not supported; write it "
                         "uncompressed or with Zstandard (ktx create --zstd)")
    fmt = BY_VK.get(vk)
    if fmt is None:
        raise InputError(f"{source}: KTX2 vkFormat {vk} is not one envbake reads; it reads "
                         + ", ".join(f"{f.vk} ({f.name})" for f in FORMATS.values() if f.vk))
    if faces not in (1, 6) or depth > 1:
        raise InputError(f"{source}: KTX2 with faceCount {faces} and pixelDepth {depth}: envbake "
                         "reads 2D textures and cube maps")
    check_dimensions(source, width, max(1, height))
    if faces == 6 and width != height:
        raise InputError(f"{source}: KTX2 cube map faces are {width}x{height}, not square")
    levels_n = max(1, level_count)
    if levels_n > max(width, height).bit_length() or layers > MAX_LAYERS:
        raise InputError(f"{source}: KTX2 header claims {level_count} levels and {layers} layers "
                         f"for a {width}x{height} texture")
    index_end = 12 + HEADER.size + LEVEL.size * levels_n
    if len(data) < index_end or dfd_offset + dfd_length > len(data) or kvd_offset + kvd_length > len(data):
        raise InputError(f"{source}: truncated KTX2 header or index")
    dfd = bytes(data[dfd_offset:dfd_offset + dfd_length])

    def key(layout):     # the block formats envbake only reads: colour model, block, bytes
        return layout[:3] if layout and fmt.block > 1 and fmt.name != "bc6h" else layout
    if key(_layout(dfd)) != key(_layout(data_format_descriptor(fmt, supercompressed=bool(scheme)))):
        raise InputError(f"{source}: its Data Format Descriptor (colour model, texel block, bytes "
                         f"or samples {_layout(dfd)}) does not describe vkFormat {vk} ({fmt.name})"
                         + (" with Zstandard supercompression (bytesPlane0 0)" if scheme else ""))
    key_values, pos = {}, kvd_offset
    while pos + 4 <= kvd_offset + kvd_length:
        (length,) = struct.unpack_from("<I", data, pos)
        payload = bytes(data[pos + 4:pos + 4 + length])
        key, _, value = payload.partition(b"\0")
        key_values[key.decode("utf-8", "replace")] = _text(value)
        pos += 4 + length + (-length % 4)
    elements = max(1, layers) * faces
    shapes = [(max(1, max(1, height) >> m), max(1, width >> m)) for m in range(levels_n)]
    image = KTX2Image(format=fmt.name, cube=faces == 6, layers=layers, width=width,
                      height=max(1, height), level_sizes=shapes, key_values=key_values, dfd=dfd,
                      supercompression="zstd" if scheme == 2 else None)
    for m, (h, w) in enumerate(shapes):
        offset, length, raw_length = LEVEL.unpack_from(data, 12 + HEADER.size + LEVEL.size * m)
        size = fmt.surface_bytes(w, h)
        want = elements * size
        if offset + length > len(data) or (length if not scheme else raw_length) != want:
            raise InputError(f"{source}: KTX2 level {m} is truncated or of the wrong size "
                             f"({length} bytes at {offset}, a {w}x{h} level needs {want})")
        if decode is False:
            continue
        level_bytes = data[offset:offset + length]
        if scheme:
            level_bytes = _unzstd(level_bytes, want, f"{source}: KTX2 level {m}")
        image.levels.append(decode_surfaces(level_bytes, fmt, (h, w), elements, source))
    return image


def _unzstd(frame, length, where):
    import zstandard
    try:
        out = zstandard.ZstdDecompressor().decompress(bytes(frame), max_output_size=length)
    except zstandard.ZstdError as e:
        raise InputError(f"{where}: its Zstandard data does not decompress ({e})") from None
    if len(out) != length:
        raise InputError(f"{where}: decompresses to {len(out)} bytes, not {length}")
    return out


def read_ktx2(path, decode=True):
    return decode_ktx2(read_bytes(path), str(path), decode)
