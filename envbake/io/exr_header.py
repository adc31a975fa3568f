"""The few attributes of an OpenEXR header that envbake reads itself: `envmap` and the data
window of the first part.

OpenImageIO reports `envmap` through its own `textureformat` string (which it also writes into
the files it makes, where it takes precedence), and neither it nor the OpenEXR Python binding
reports an `envmap` value outside OpenEXR's two (latlong 0, cube 1). Layout (openexr.com,
"OpenEXR File Layout"): magic 20000630, a 4-byte version and flags, then attributes as
name\\0 type\\0 int32 size, value; a null byte ends the header.
"""
import struct

MAGIC = 20000630
ENVMAP = {0: "latlong", 1: "cube"}


def read_header(path, limit=1 << 16):
    """{name: (type, value bytes)} of the first part's header; None if `path` is not an
    OpenEXR file or its header is malformed (the image reader then reports the file)."""
    try:
        with open(path, "rb") as f:
            data = f.read(limit)
    except OSError:
        return None
    if len(data) < 8 or struct.unpack("<i", data[:4])[0] != MAGIC:
        return None
    attrs, pos = {}, 8
    while pos < len(data) and data[pos] != 0:
        name_end = data.find(b"\0", pos)
        type_end = data.find(b"\0", name_end + 1)
        if name_end < 0 or type_end < 0 or type_end + 5 > len(data):
            return None
        size = struct.unpack("<i", data[type_end + 1:type_end + 5])[0]
        start = type_end + 5
        if size < 0 or start + size > len(data):
            return None
        name = data[pos:name_end].decode("latin-1")
        attrs[name] = (data[name_end + 1:type_end].decode("latin-1"), data[start:start + size])
        pos = start + size
    return attrs


def envmap(path):
    """'latlong', 'cube', None (no envmap attribute, or not an OpenEXR file), or
    'unknown value N' for a value OpenEXR does not define."""
    attrs = read_header(path)
    if not attrs or "envmap" not in attrs:
        return None
    kind, value = attrs["envmap"]
    if kind != "envmap" or len(value) != 1:
        return f"unknown value {value.hex() or 'empty'} (type {kind})"
    return ENVMAP.get(value[0], f"unknown value {value[0]}")
