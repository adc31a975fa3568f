"""Image files through OpenImageIO: EXR (scanline, tiled cube env maps, multi-part), HDR, PNG.

Reading returns float32 arrays (H, W, C); writing goes through a temporary file and a rename.
No pixel is computed here: writers take what they write, readers return what the file holds.
"""
import os
from dataclasses import dataclass, field

import numpy as np
import OpenImageIO as oiio

from .atomic import atomic_target
from ..errors import InputError, OutputError, UsageError

CUBE_TEXTUREFORMAT = "CubeFace Environment"   # OpenImageIO's name for envmap = cube


@dataclass
class ImageFile:
    """One decoded image file. `mips[s][m]` is subimage (EXR part) s, MIP level m, (H, W, C)."""
    path: str
    format: str                  # OpenImageIO's format name: openexr, hdr, png, ...
    pixel_type: str              # half, float, uint8 ...
    channels: tuple
    cube_env: bool               # OpenEXR envmap attribute = cube
    attributes: dict
    mips: list = field(default_factory=list)

    @property
    def pixels(self):
        return self.mips[0][0]


def _attributes(spec):
    out = {}
    for a in spec.extra_attribs:
        try:
            out[a.name] = a.value
        except Exception:  # noqa: BLE001 - OpenImageIO types Python cannot show
            continue
    return out


def read_image(path, all_levels=False):
    """Read an image file with OpenImageIO. all_levels: every EXR part and MIP level, else
    only the top level of the first part."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    if os.path.isdir(path):
        raise InputError(f"{path}: is a directory, not an image")
    inp = oiio.ImageInput.open(path)
    if inp is None:
        msg = oiio.geterror().strip().splitlines()
        detail = f" ({msg[-1]})" if msg else ""
        raise InputError(f"{path}: not an image envbake can read{detail}; "
                         "use an OpenEXR, Radiance HDR, PNG or DDS file")
    try:
        spec = inp.spec()
        image = ImageFile(path=path, format=inp.format_name(), pixel_type=str(spec.format),
                          channels=tuple(spec.channelnames),
                          cube_env=spec.get_string_attribute("textureformat") == CUBE_TEXTUREFORMAT,
                          attributes=_attributes(spec))
        sub = 0
        while True:
            levels = []
            mip = 0
            while inp.seek_subimage(sub, mip):
                levels.append(_read_level(inp, path, sub, mip))
                mip += 1
                if not all_levels:
                    break
            if not levels:
                break
            image.mips.append(levels)
            sub += 1
            if not all_levels:
                break
    finally:
        inp.close()
    if not image.mips:
        raise InputError(f"{path}: holds no image")
    return image


def _read_level(inp, path, subimage, miplevel):
    spec = inp.spec()
    nch = spec.nchannels
    data = inp.read_image(subimage, miplevel, 0, nch, "float")
    err = inp.geterror()
    if data is None or err:
        raise InputError(f"{path}: truncated or corrupt image data"
                         f"{' (' + err.strip().splitlines()[-1] + ')' if err else ''}; "
                         "re-export or re-download the file")
    data = np.asarray(data, np.float32).reshape(spec.height, spec.width, nch)
    return data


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
    pixels = np.ascontiguousarray(pixels, np.float32)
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
    path = os.fspath(path)
    n = chain[0].shape[1]
    spec = _spec(n, 6 * n, chain[0].shape[2], pixel_type, attributes)
    spec.tile_width = spec.tile_height = min(64, n)
    spec.attribute("textureformat", CUBE_TEXTUREFORMAT)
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
