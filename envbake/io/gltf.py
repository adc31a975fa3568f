"""glTF 2.0 files, as containers: a .glb (binary glTF) or a .gltf with its separate files, read
into (JSON document, binary chunk) and written back, nothing of the document changed but what
the caller changes (glTF 2.0 specification, section "GLB File Format Specification").

    GLB   header   magic 0x46546C67 ("glTF"), version 2, total length      (3 x uint32 LE)
          chunk 0  length, type 0x4E4F534A ("JSON"), UTF-8 JSON padded with spaces to 4 bytes
          chunk 1  length, type 0x004E4942 ("BIN\\0"), the bytes of buffers[0] (the buffer
                   without a uri), padded with zeros to 4 bytes                  (optional)

A buffer or image with a relative uri names a file beside the .gltf/.glb; such uris are
rewritten relative to the new file when it is written into another folder, so they keep
naming the same files. data: uris and absolute uris are kept as they are.
"""
import base64
import json
import os
import posixpath
import struct
import urllib.parse
from dataclasses import dataclass
from typing import Optional

from ..errors import InputError, UsageError
from .atomic import write_bytes
from .files import read_bytes

GLB_MAGIC, GLB_VERSION = 0x46546C67, 2
CHUNK_JSON, CHUNK_BIN = 0x4E4F534A, 0x004E4942
EXTENSIONS = (".glb", ".gltf")


@dataclass
class Gltf:
    doc: dict                    # the JSON document
    binary: Optional[bytes]      # a GLB's BIN chunk (buffers[0]), None for a .gltf or no chunk
    folder: str                  # where its relative uris point
    path: str = ""               # the file it was read from


def container(path):
    """'.glb' or '.gltf' by the name's extension; UsageError for anything else."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext not in EXTENSIONS:
        raise UsageError(f"{path}: a glTF file is named .glb (binary, one file) or .gltf (JSON "
                         "with separate files)")
    return ext


def read(path):
    """The Gltf of a .glb or .gltf file; InputError for anything that is not glTF 2.0."""
    path = os.fspath(path)
    data = read_bytes(path)
    binary = None
    if data[:4] == struct.pack("<I", GLB_MAGIC):
        text, binary = _glb_chunks(data, path)
    else:
        text = data
    try:
        doc = json.loads(text.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{path}: not a glTF file (its JSON does not parse: {exc}); give a .glb "
                         "or .gltf") from None
    version = doc.get("asset", {}).get("version") if isinstance(doc, dict) else None
    if not isinstance(version, str) or not version.startswith("2."):
        raise InputError(f"{path}: not a glTF 2.0 file (asset.version {version!r}); give a "
                         "glTF 2.0 .glb or .gltf")
    buffers = doc.get("buffers") or [{"uri": ""}]
    if not isinstance(buffers, list) or not all(isinstance(b, dict) for b in buffers):
        raise InputError(f"{path}: 'buffers' must be a list of objects")
    if "uri" not in buffers[0] and len(binary or b"") < buffers[0].get("byteLength", 0):
        raise InputError(f"{path}: buffer 0 has no uri and the GLB binary chunk is missing or "
                         "short; give a complete .glb or .gltf")
    return Gltf(doc, binary, os.path.dirname(os.path.abspath(path)), path)


def _glb_chunks(data, path):
    if len(data) < 20:
        raise InputError(f"{path}: a GLB shorter than its header ({len(data)} bytes)")
    _, version, length = struct.unpack_from("<III", data, 0)
    if version != GLB_VERSION or length > len(data):
        raise InputError(f"{path}: GLB version {version}, length {length} of {len(data)} bytes; "
                         "envbake reads glTF 2.0 GLBs")
    chunks, offset = [], 12
    while offset + 8 <= length:
        size, kind = struct.unpack_from("<II", data, offset)
        if offset + 8 + size > length:
            raise InputError(f"{path}: a GLB chunk runs past the end of the file")
        chunks.append((kind, data[offset + 8:offset + 8 + size]))
        offset += 8 + size + (-size % 4)
    if not chunks or chunks[0][0] != CHUNK_JSON:
        raise InputError(f"{path}: a GLB whose first chunk is not JSON")
    binary = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == CHUNK_BIN else None
    return chunks[0][1], binary


def uri_bytes(uri, folder, what):
    """The bytes a buffer or image uri names: a data: uri or a file relative to `folder`."""
    if uri.startswith("data:"):
        head, _, payload = uri.partition(",")
        return base64.b64decode(payload) if head.endswith(";base64") else \
            urllib.parse.unquote_to_bytes(payload)
    if "://" in uri:
        raise InputError(f"{what}: uri {uri!r} is not a local file; envbake reads local files")
    return read_bytes(os.path.join(folder, urllib.parse.unquote(uri)))


def buffer_bytes(gltf, index, what):
    buffers = gltf.doc.get("buffers", [])
    if not 0 <= index < len(buffers):
        raise InputError(f"{what}: buffer {index} does not exist")
    uri = buffers[index].get("uri")
    if uri is None:
        if index != 0 or gltf.binary is None:
            raise InputError(f"{what}: buffer {index} has no uri and no GLB binary chunk")
        return gltf.binary
    return uri_bytes(uri, gltf.folder, what)


def image_bytes(gltf, index, what):
    """The encoded bytes of images[index] (from its bufferView or its uri)."""
    images = gltf.doc.get("images", [])
    if not isinstance(index, int) or not 0 <= index < len(images):
        raise InputError(f"{what}: image {index!r} does not exist")
    image = images[index]
    if "uri" in image:
        return uri_bytes(image["uri"], gltf.folder, what)
    try:
        view = gltf.doc["bufferViews"][image["bufferView"]]
        start = view.get("byteOffset", 0)
        data = buffer_bytes(gltf, view["buffer"], what)
        return data[start:start + view["byteLength"]]
    except (KeyError, IndexError, TypeError) as exc:
        raise InputError(f"{what}: image {index} has neither a uri nor a valid bufferView "
                         f"({type(exc).__name__})") from None


def relocate_uris(doc, old_folder, new_folder):
    """Rewrite relative buffer and image uris of `doc` (in place) so that they name the same
    files from `new_folder`."""
    if os.path.abspath(old_folder) == os.path.abspath(new_folder):
        return
    for key in ("buffers", "images"):
        for item in doc.get(key, []):
            uri = item.get("uri")
            if isinstance(uri, str) and not uri.startswith("data:") and "://" not in uri:
                target = os.path.join(old_folder, urllib.parse.unquote(uri))
                rel = os.path.relpath(target, new_folder).replace(os.sep, "/")
                item["uri"] = urllib.parse.quote(posixpath.normpath(rel))


def encode_json(doc):
    return json.dumps(doc, ensure_ascii=False, separators=(",", ":")).encode("utf-8")


def encode_glb(doc, binary):
    """The bytes of a GLB: `doc` as its JSON chunk, `binary` (or None) as its BIN chunk."""
    text = encode_json(doc)
    text += b" " * (-len(text) % 4)
    body = struct.pack("<II", len(text), CHUNK_JSON) + text
    if binary is not None:
        binary = bytes(binary) + b"\0" * (-len(binary) % 4)
        body += struct.pack("<II", len(binary), CHUNK_BIN) + binary
    return struct.pack("<III", GLB_MAGIC, GLB_VERSION, 12 + len(body)) + body


def write(path, doc, binary, files):
    """Write a glTF: a .glb (doc + binary), or a .gltf with `files` ({relative name: bytes},
    written first) beside it; each through a temporary file and a rename, the .gltf or .glb
    last."""
    if container(path) == ".glb":
        write_bytes(path, encode_glb(doc, binary))
        return
    folder = os.path.dirname(os.path.abspath(path))
    for name, data in files.items():
        write_bytes(os.path.join(folder, name), data)
    write_bytes(path, encode_json(doc) + b"\n")
