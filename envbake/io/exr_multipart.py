"""A writer for multi-part, tiled, MIP-mapped OpenEXR files: one cube env map per part.

OpenImageIO writes MIP-mapped OpenEXR files, but cannot append MIP levels to the parts of a
multi-part file, so cube-map arrays are written here, following the OpenEXR file layout
(openexr.com, "OpenEXR File Layout"): magic and version (multi-part bit), one header per part
ended by a null byte and the list by another, one offset table per part, then the chunks, each
a tile: part number, tile x, tile y, level x, level y, data size, data. Channels are B, G, R
(alphabetical), half or float, ZIP-compressed per tile (byte interleave, delta predictor,
zlib) unless that is not smaller. Pixels are only packed here, never computed.
"""
import struct
import zlib

import numpy as np

from .ranges import fit_levels

MAGIC = 20000630
VERSION = 2
MULTIPART = 0x1000
LONG_NAMES = 0x400
HALF, FLOAT = 1, 2
NO_COMPRESSION, ZIP_COMPRESSION = 0, 3
MIPMAP_LEVELS, ROUND_DOWN = 1, 0
ENVMAP_CUBE = 1


def _attr(name, type_name, payload):
    return name.encode() + b"\0" + type_name.encode() + b"\0" + struct.pack("<i", len(payload)) + payload


def _chlist(names, pixel_type):
    body = b"".join(n.encode() + b"\0" + struct.pack("<iB3xii", pixel_type, 0, 1, 1) for n in names)
    return body + b"\0"


def _value_attr(name, value):
    if isinstance(value, bool) or isinstance(value, int):
        return _attr(name, "int", struct.pack("<i", int(value)))
    if isinstance(value, float):
        return _attr(name, "float", struct.pack("<f", value))
    return _attr(name, "string", str(value).encode())


def _zip(raw):
    """OpenEXR's ZIP: even bytes then odd bytes, delta-predicted, then zlib."""
    b = np.frombuffer(raw, np.uint8)
    t = np.concatenate([b[0::2], b[1::2]]).astype(np.int16)
    d = t.copy()
    d[1:] = (t[1:] - t[:-1] + 128) & 0xFF
    return zlib.compress(d.astype(np.uint8).tobytes(), 6)


def _level_shapes(width, height):
    shapes = [(height, width)]
    while shapes[-1] != (1, 1):
        h, w = shapes[-1]
        shapes.append((max(1, h // 2), max(1, w // 2)))
    return shapes


def encode_multipart_cubes(chains, pixel_type="half", part_attributes=None, tile=64,
                           target="OpenEXR file"):
    """Bytes of a multi-part OpenEXR file: chains[k] is cube k's whole MIP chain of 1 x 6 strips
    [(6n, n, 3), (3n, n/2, 3), ... (1, 1, 3)] in OpenEXR's round-down order. Values beyond
    half's range are clamped (one warning naming `target`)."""
    exr_type = HALF if pixel_type == "half" else FLOAT
    dtype = "<f2" if exr_type == HALF else "<f4"
    flat = fit_levels([lv for chain in chains for lv in chain], pixel_type, target)
    chains = [flat[k * len(chains[0]):(k + 1) * len(chains[0])] for k in range(len(chains))]
    height, width = chains[0][0].shape[:2]
    tile = min(tile, width)
    shapes = _level_shapes(width, height)
    for chain in chains:
        if [lv.shape[:2] for lv in chain] != shapes:
            raise ValueError("every part needs the whole round-down MIP chain")
    tiles = [(ty, tx, lv) for lv, (h, w) in enumerate(shapes)
             for ty in range(-(-h // tile)) for tx in range(-(-w // tile))]
    headers = []
    for k in range(len(chains)):
        attrs = dict((part_attributes or [{}] * len(chains))[k])
        a = [
            _attr("channels", "chlist", _chlist(["B", "G", "R"], exr_type)),
            _attr("compression", "compression", bytes([ZIP_COMPRESSION])),
            _attr("dataWindow", "box2i", struct.pack("<4i", 0, 0, width - 1, height - 1)),
            _attr("displayWindow", "box2i", struct.pack("<4i", 0, 0, width - 1, height - 1)),
            _attr("lineOrder", "lineOrder", bytes([0])),
            _attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)),
            _attr("screenWindowCenter", "v2f", struct.pack("<2f", 0.0, 0.0)),
            _attr("screenWindowWidth", "float", struct.pack("<f", 1.0)),
            _attr("tiles", "tiledesc", struct.pack("<IIB", tile, tile, MIPMAP_LEVELS | ROUND_DOWN << 4)),
            _attr("envmap", "envmap", bytes([ENVMAP_CUBE])),
            _attr("name", "string", attrs.pop("name", f"cube{k}").encode()),
            _attr("type", "string", b"tiledimage"),
            _attr("chunkCount", "int", struct.pack("<i", len(tiles))),
        ]
        a += [_value_attr(key, value) for key, value in sorted(attrs.items())]
        headers.append(b"".join(a) + b"\0")
    long_names = any(len(key) > 31 for attrs in (part_attributes or []) for key in attrs)
    head = struct.pack("<ii", MAGIC, VERSION | MULTIPART | (LONG_NAMES if long_names else 0))
    head += b"".join(headers) + b"\0"
    chunks = []
    for k, chain in enumerate(chains):
        for ty, tx, lv in tiles:
            img = chain[lv]
            block = img[ty * tile:(ty + 1) * tile, tx * tile:(tx + 1) * tile]
            # per scanline of the tile: all B samples, then G, then R
            raw = np.ascontiguousarray(block[..., ::-1].transpose(0, 2, 1)).astype(dtype).tobytes()
            packed = _zip(raw)
            data = packed if len(packed) < len(raw) else raw
            chunks.append((k, struct.pack("<6i", k, tx, ty, lv, lv, len(data)) + data))
    table_size = 8 * len(chains) * len(tiles)
    offset = len(head) + table_size
    offsets = []
    for _, chunk in chunks:
        offsets.append(offset)
        offset += len(chunk)
    return head + struct.pack(f"<{len(offsets)}Q", *offsets) + b"".join(c for _, c in chunks)
