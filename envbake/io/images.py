"""Image files through OpenImageIO: EXR (scanline, tiled cube env maps, multi-part), HDR, PNG.

Reading returns float32 arrays (H, W, C); writing goes through a temporary file and a rename.
No pixel is computed here: writers take what they write, readers return what the file holds.
"""
import contextlib
import os
import sys
import tempfile
import threading
from dataclasses import dataclass, field

import numpy as np
import OpenImageIO as oiio

from ..errors import InputError, OutputError, UsageError
from . import exr_header
from .atomic import atomic_target
from .limits import check_dimensions
from .ranges import fit_levels

CUBE_TEXTUREFORMAT = "CubeFace Environment"   # OpenImageIO's name for envmap = cube


@dataclass
class ImageFile:
    """One decoded image file. `mips[s][m]` is subimage (EXR part) s, MIP level m, (H, W, C)."""
    path: str
    format: str                  # OpenImageIO's format name: openexr, hdr, png, ...
    pixel_type: str              # half, float, uint8 ...
    channels: tuple
    envmap: str                  # OpenEXR's envmap attribute: None, latlong, cube, unknown value N
    attributes: dict
    mips: list = field(default_factory=list)

    @property
    def pixels(self):
        return self.mips[0][0]

    @property
    def cube_env(self):
        return self.envmap == "cube"

    @property
    def integer(self):
        """The file stores integer texels (8- or 16-bit PNG, JPEG, TIFF): LDR values that
        OpenImageIO reads as 0..1, with no transfer function undone."""
        return self.pixel_type in ("uint8", "int8", "uint16", "int16", "uint", "int")


def _attributes(spec):
    out = {}
    for a in spec.extra_attribs:
        try:
            out[a.name] = a.value
        except Exception:  # noqa: BLE001 - OpenImageIO types Python cannot show, names not UTF-8
            continue
    return out


def _text(getter, default=""):
    """A string from OpenImageIO, which raises UnicodeDecodeError for bytes a corrupt file put
    into a name or an error message."""
    try:
        return getter()
    except UnicodeDecodeError:
        return default


_CAPTURE = threading.Lock()


@contextlib.contextmanager
def _c_stderr_captured(sink):
    """Route the process's C-level stderr (file descriptor 2) into `sink` (a list) while the
    block runs: libpng and libjpeg print their complaints there by themselves, and envbake
    reports an input's problem in one line of its own. One reader at a time (the descriptor
    is the process's); envbake's own lines that another thread logged meanwhile (`bake
    --each`) go on to the real stderr."""
    with _CAPTURE:
        sys.stderr.flush()
        saved = os.dup(2)
        with tempfile.TemporaryFile() as tmp:
            os.dup2(tmp.fileno(), 2)
            try:
                yield
            finally:
                sys.stderr.flush()
                os.dup2(saved, 2)
                os.close(saved)
                tmp.seek(0)
                lines = tmp.read().decode("utf-8", "replace").split("\n")
                ours = [line for line in lines if line.startswith("envbake: ")]
                if ours:
                    os.write(2, ("\n".join(ours) + "\n").encode())
                sink.extend(line for line in lines if not line.startswith("envbake: "))


def _last_line(*messages):
    lines = [ln.strip() for m in messages for ln in (m if isinstance(m, list) else m.splitlines())
             if ln.strip()]
    return lines[-1][:160] if lines else ""


def read_image(path, all_levels=False):
    """Read an image file with OpenImageIO. all_levels: every EXR part and MIP level, else
    only the top level of the first part. Any malformed file is an InputError."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    if os.path.isdir(path):
        raise InputError(f"{path}: is a directory, not an image")
    c_messages = []
    with _c_stderr_captured(c_messages):
        inp = oiio.ImageInput.open(path)
        if inp is None:
            detail = _last_line(_text(oiio.geterror), c_messages)
            raise InputError(f"{path}: not an image envbake can read"
                             f"{f' ({detail})' if detail else ''}; "
                             "use an OpenEXR, Radiance HDR, PNG, JPEG, TIFF, DDS or KTX2 file "
                             "(docs/inputs-formats.md)")
        try:
            image = _read_open(inp, path, all_levels, c_messages)
        finally:
            inp.close()
    if not image.mips:
        raise InputError(f"{path}: holds no image")
    return image


def _read_open(inp, path, all_levels, c_messages):
    spec = inp.spec()
    if spec.deep:
        raise InputError(f"{path}: deep (multi-sample) images are not environment maps")
    format_name = _text(inp.format_name, "?")
    envmap = exr_header.envmap(path) if format_name == "openexr" else None
    if envmap not in (None, "latlong", "cube"):
        raise InputError(f"{path}: OpenEXR envmap attribute has an {envmap}; OpenEXR defines "
                         "0 (latlong) and 1 (cube); fix or remove the attribute")
    image = ImageFile(path=path, format=format_name,
                      pixel_type=_text(lambda: str(spec.format), "?"),
                      channels=tuple(_text(lambda: tuple(spec.channelnames), ())),
                      envmap=envmap,
                      attributes=_attributes(spec))
    sub = 0
    while True:
        levels = []
        mip = 0
        while inp.seek_subimage(sub, mip):
            levels.append(_read_level(inp, path, sub, mip, c_messages))
            mip += 1
            if not all_levels:
                break
        if not levels:
            break
        image.mips.append(levels)
        sub += 1
        if not all_levels:
            break
    return image


def _read_level(inp, path, subimage, miplevel, c_messages):
    spec = inp.spec()
    nch = spec.nchannels
    check_dimensions(path, spec.width, spec.height, max(1, spec.depth), nch)
    data = inp.read_image(subimage, miplevel, 0, nch, "float")
    err = _text(inp.geterror)
    if data is None or err or np.size(data) != spec.width * spec.height * max(1, spec.depth) * nch:
        detail = _last_line(err, c_messages)
        raise InputError(f"{path}: truncated or corrupt image data"
                         f"{f' ({detail})' if detail else ''}; re-export or re-download the file")
    return np.asarray(data, np.float32).reshape(spec.height, spec.width, nch)


def _spec(width, height, channels, pixel_type, attributes):
    spec = oiio.ImageSpec(width, height, channels, pixel_type)
    spec.channelnames = ("R", "G", "B", "A")[:channels] if channels > 1 else ("Y",)
    spec.attribute("DateTime", "")      # OpenImageIO stamps the time otherwise: keep files reproducible
    for key, value in (attributes or {}).items():
        spec.attribute(key, value)
    return spec


def _check_pixel_type(path, pixel_type):
    ext = os.path.splitext(path)[1].lower()
    allowed = {".exr": ("half", "float"), ".hdr": ("float",), ".png": ("uint8", "uint16")}
    if ext not in allowed:
        raise UsageError(f"{path}: unknown output extension {ext!r}; use .exr, .hdr, .png or .dds")
    return pixel_type if pixel_type in allowed[ext] else allowed[ext][0]


def write_image(path, pixels, pixel_type="half", attributes=None):
    """Write one image (H, W, C) as .exr (half/float), .hdr or .png (uint8/uint16)."""
    path = os.fspath(path)
    pixel_type = _check_pixel_type(path, pixel_type)
    pixels = np.ascontiguousarray(fit_levels([pixels], pixel_type, path)[0])
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    h, w, c = pixels.shape
    if os.path.splitext(path)[1].lower() == ".hdr" and c != 3:
        pixels = np.ascontiguousarray(np.concatenate(
            [pixels, np.zeros((h, w, 3 - c), np.float32)], -1)[..., :3])
        c = 3
    spec = _spec(w, h, c, pixel_type, attributes)
    if path.lower().endswith(".exr"):
        spec.attribute("compression", "zip")
    with atomic_target(path) as tmp:
        out = oiio.ImageOutput.create(tmp)
        if out is None or not out.open(tmp, spec):
            raise OutputError(f"{path}: cannot write: {oiio.geterror().strip()}")
        ok = out.write_image(pixels)
        out.close()
        if not ok:
            raise OutputError(f"{path}: write failed: {out.geterror().strip()}")


def write_exr_cube(path, chain, pixel_type="half", attributes=None):
    """Write the whole MIP chain of 1 x 6 face strips [(6n, n, C), (3n, n/2, C), ..., (1, 1, C)]
    as one tiled, MIP-mapped OpenEXR cube env map (envmap = cube)."""
    write_exr_mipmapped(path, chain, pixel_type, attributes, CUBE_TEXTUREFORMAT)


def write_exr_mipmapped(path, chain, pixel_type="half", attributes=None,
                        textureformat="Plain Texture"):
    """Write a whole MIP chain [(h, w, C), (h >> 1, w >> 1, C), ..., (1, 1, C)] (OpenEXR's
    ROUND_DOWN sizes) as one tiled, MIP-mapped OpenEXR image."""
    path = os.fspath(path)
    chain = fit_levels(chain, pixel_type, path)
    height, n = chain[0].shape[:2]
    spec = _spec(n, height, chain[0].shape[2], pixel_type, attributes)
    spec.tile_width = spec.tile_height = min(64, n)
    spec.attribute("textureformat", textureformat)
    spec.attribute("compression", "zip")
    with atomic_target(path) as tmp:
        out = oiio.ImageOutput.create(tmp)
        if out is None or not out.open(tmp, spec):
            raise OutputError(f"{path}: cannot write: {oiio.geterror().strip()}")
        for m, strip in enumerate(chain):
            if m:
                s = oiio.ImageSpec(spec)
                s.width, s.height = strip.shape[1], strip.shape[0]
                s.full_width, s.full_height = s.width, s.height
                if not out.open(tmp, s, "appendmiplevel"):
                    raise OutputError(f"{path}: cannot write MIP level {m}: {out.geterror()}")
            if not out.write_image(np.ascontiguousarray(strip, np.float32)):
                raise OutputError(f"{path}: write failed: {out.geterror().strip()}")
        out.close()
