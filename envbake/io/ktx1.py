"""KTX 1.1 cube maps as Filament's ktxreader reads them (Khronos KTX File Format Specification
1.1; Filament libs/ktxreader/src/Ktx1Reader.cpp). No PyPI package writes KTX1.

File layout, all little-endian:

    identifier      AB 4B 54 58 20 31 31 BB 0D 0A 1A 0A  ("«KTX 11»\\r\\n\\x1A\\n")
    header          endianness 0x04030201, glType, glTypeSize, glFormat, glInternalFormat,
                    glBaseInternalFormat, pixelWidth, pixelHeight, pixelDepth (0),
                    numberOfArrayElements (0), numberOfFaces (6), numberOfMipmapLevels,
                    bytesOfKeyValueData                                       13 x uint32
    key/value data  per pair: uint32 keyAndValueByteSize, key\\0value\\0, padding to 4
    per level       uint32 imageSize (one face's bytes, for a cube that is not an array),
                    then each face (+X -X +Y -Y +Z -Z), row 0 first, padded to 4

Formats, as Ktx1Reader maps them to Filament's (toPixelDataType, toPixelDataFormat,
toTextureFormat):

    r11g11b10f  glType 0x8C3A, glFormat RGB, glInternalFormat R11F_G11F_B10F (0x8C3A): the
                type Filament's reader turns into UINT_10F_11F_11F_REV (Ktx1Bundle's own
                R11F_G11F_B10F constant in glType, as cmgen writes it; 4 bytes a texel)
    rgb32f      glType FLOAT, glFormat RGB, glInternalFormat RGB32F (12 bytes a texel)
"""
import struct
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, UsageError
from .files import read_bytes
from .formats import FORMATS, decode_surface, encode_surface
from .limits import check_dimensions
from .ranges import fit_levels

IDENTIFIER = b"\xabKTX 11\xbb\r\n\x1a\n"
HEADER = struct.Struct("<13I")
ENDIAN = 0x04030201
GL_RGB, GL_FLOAT = 0x1907, 0x1406
GL_R11F_G11F_B10F, GL_RGB32F = 0x8C3A, 0x8815
# envbake format -> (glType, glTypeSize, glFormat, glInternalFormat, glBaseInternalFormat)
GL = {"r11g11b10f": (GL_R11F_G11F_B10F, 4, GL_RGB, GL_R11F_G11F_B10F, GL_RGB),
      "rgb32f": (GL_FLOAT, 4, GL_RGB, GL_RGB32F, GL_RGB)}
BY_GL = {(t, i): name for name, (t, _, _, i, _) in GL.items()}


def _pad4(data):
    return data + b"\0" * (-len(data) % 4)


def _key_values(pairs):
    out = b""
    for key, value in pairs.items():
        payload = key.encode() + b"\0" + value.encode() + b"\0"
        out += struct.pack("<I", len(payload)) + _pad4(payload)
    return out


def encode_ktx1(levels, format="r11g11b10f", key_values=None, target="KTX1 file"):
    """Bytes of a KTX1 cube map. levels[m]: (6, n, n, 3) float, level 0 first; key_values:
    str -> str in the order given (e.g. Filament's "sh")."""
    if format not in GL:
        raise UsageError(f"KTX1 format {format!r}: envbake writes {', '.join(GL)}")
    fmt = FORMATS[format]
    size = levels[0].shape[1]
    levels = fit_levels([np.asarray(lv)[..., :3] for lv in levels], format, target)
    gl_type, type_size, gl_format, internal, base = GL[format]
    kvd = _key_values(key_values or {})
    header = HEADER.pack(ENDIAN, gl_type, type_size, gl_format, internal, base, size, size, 0, 0,
                         6, len(levels), len(kvd))
    body = b""
    for level in levels:
        faces = [_pad4(encode_surface(level[f], fmt)) for f in range(6)]
        body += struct.pack("<I", len(faces[0])) + b"".join(faces)
    return IDENTIFIER + header + kvd + body


@dataclass
class KTX1Image:
    format: str
    size: int
    key_values: dict
    levels: list = field(default_factory=list)


def decode_ktx1(data, source="KTX1 file"):
    """Parse the KTX1 cube maps envbake writes; InputError naming anything else."""
    if len(data) < len(IDENTIFIER) + HEADER.size or data[:12] != IDENTIFIER:
        raise InputError(f"{source}: not a KTX1 file (no KTX 11 identifier)")
    (endian, gl_type, _type_size, _gl_format, internal, _base, width, height, depth, elements,
     faces, level_count, kvd_length) = HEADER.unpack_from(data, 12)
    name = BY_GL.get((gl_type, internal))
    if endian != ENDIAN or name is None or faces != 6 or elements or depth:
        raise InputError(f"{source}: a KTX1 file envbake does not read (glType {gl_type:#x}, "
                         f"glInternalFormat {internal:#x}, {faces} faces); it reads the cube maps "
                         "it writes: " + ", ".join(GL))
    check_dimensions(source, width, height)
    fmt = FORMATS[name]
    pos = 12 + HEADER.size
    end = pos + kvd_length
    key_values = {}
    while pos + 4 <= end:
        (length,) = struct.unpack_from("<I", data, pos)
        key, _, value = bytes(data[pos + 4:pos + 4 + length]).partition(b"\0")
        key_values[key.decode("utf-8", "replace")] = value.rstrip(b"\0").decode("utf-8", "replace")
        pos += 4 + length + (-length % 4)
    pos = end
    image = KTX1Image(name, width, key_values)
    for m in range(max(1, level_count)):
        n = max(1, width >> m)
        if pos + 4 > len(data):
            raise InputError(f"{source}: KTX1 level {m} is missing (truncated file)")
        (image_size,) = struct.unpack_from("<I", data, pos)
        want = fmt.surface_bytes(n, n)
        if image_size != want or pos + 4 + 6 * image_size > len(data):
            raise InputError(f"{source}: KTX1 level {m} is truncated or of the wrong size "
                             f"({image_size} bytes a face, a {n}x{n} face needs {want})")
        pos += 4
        level = np.empty((6, n, n, 3), np.float32)
        for f in range(6):
            level[f] = decode_surface(data[pos:pos + want], fmt, (n, n), source)
            pos += want + (-want % 4)
        image.levels.append(level)
    return image


def read_ktx1(path):
    return decode_ktx1(read_bytes(path), str(path))
