"""Which file holds what: environments in, cube maps and images out, chosen by extension.

Decoding and encoding live in images.py (OpenImageIO) and dds.py; this module only dispatches
and checks that what a file holds makes sense as an environment.
"""
import os

import numpy as np

from . import dds, images, layouts, spaces
from .atomic import write_bytes
from .environment import Environment, as_rgb, sanitize_pixels
from .errors import InputError, UsageError
from .geometry import FACE_SHORT



def _ext(path):
    return os.path.splitext(os.fspath(path))[1].lower()


# --------------------------------------------------------------------------- reading

def _environment_from_image(img, source):
    """An environment from one 2D image: a latlong, cross or strip by its aspect ratio."""
    h, w = img.shape[:2]
    layout = layouts.detect_layout(w, h, source)
    if layout == "latlong":
        return "latlong", img, layout
    return "cube", layouts.faces_from_layout(img, layout), layout


def _read_raw(path):
    """(kind, pixels, layout) of any supported environment file, without validation."""
    path = os.fspath(path)
    if "{face}" in path:
        faces = []
        for short in FACE_SHORT:
            name = path.replace("{face}", short)
            img = images.read_image(name).pixels
            if img.shape[0] != img.shape[1] or (faces and img.shape[:2] != faces[0].shape[:2]):
                raise InputError(f"{name}: face is {img.shape[1]}x{img.shape[0]}; all six faces "
                                 "must be square and of one size")
            faces.append(as_rgb(img))
        return "cube", np.stack(faces), "faces"
    if _ext(path) == ".dds":
        d = dds.read_dds(path)
        if d.cube:
            return "cube", as_rgb(d.levels[0][:6]), "dds-cube"
        kind, pixels, layout = _environment_from_image(as_rgb(d.levels[0][0]), path)
        return kind, pixels, layout
    img = images.read_image(path)
    pixels = as_rgb(img.pixels)
    if img.cube_env:
        n = pixels.shape[1]
        if pixels.shape[0] != 6 * n:
            raise InputError(f"{path}: an OpenEXR cube env map must be a 1x6 strip of faces, "
                             f"not {pixels.shape[1]}x{pixels.shape[0]}")
        return "cube", pixels.reshape(6, n, n, 3), "exr-cube"
    return _environment_from_image(pixels, path)


def load_environment(path, sanitize=False, input_space=None, working_space=None):
    """Read an environment map: latlong .exr/.hdr, a cross or strip image, an OpenEXR cube env
    map, a DDS cube map or 2D texture, or six face files given as a pattern with '{face}'
    (px nx py ny pz nz). Returns an Environment in `working_space` (default linear sRGB)."""
    kind, pixels, layout = _read_raw(path)
    pixels = sanitize_pixels(pixels, os.fspath(path), sanitize)
    pixels = spaces.convert(pixels, input_space, working_space)
    if input_space is not None or working_space is not None:
        pixels = np.maximum(pixels, 0)       # out-of-gamut colours have no negative radiance
    return Environment(kind=kind, pixels=np.ascontiguousarray(pixels, np.float32),
                       source=os.fspath(path), layout=layout,
                       colour_space=spaces.canonical_name(working_space))


# --------------------------------------------------------------------------- writing

def write_cube(path, cubes, format="rgba16f", dds_header="dx10", attributes=None,
               part_attributes=None):
    """Write cube mip chains (a list of cubes, each a list of (6, n, n, C) levels) to one .dds
    (a cube map, or a cube-map array for several) or .exr (OpenEXR cube env map, one part per
    cube). format: a DDS format, or for EXR 'half'/'float' (rgba16f -> half, rgba32f -> float)."""
    ext = _ext(path)
    if ext == ".dds":
        if format not in dds.WRITABLE_CUBE:
            raise UsageError(f"--format {format} cannot hold a cube map; use one of "
                             f"{', '.join(dds.WRITABLE_CUBE)}")
        levels = [np.concatenate([c[m] for c in cubes]) for m in range(len(cubes[0]))]
        data = dds.encode_dds(levels, format, cube=True, legacy=(dds_header == "legacy"))
        write_bytes(path, data)
    elif ext == ".exr" and len(cubes) == 1:
        images.write_exr_cube(path, cubes[0], exr_pixel_type(format),
                              dict(attributes or {}, **(part_attributes or [{}])[0]))
    elif ext == ".exr":
        # an array: one part per cube (OpenImageIO cannot write MIP levels into parts)
        from .exr_multipart import encode_multipart_cubes
        parts = [dict(attributes or {}, **((part_attributes or [{}] * len(cubes))[k]),
                      **{"envbake:levels": len(c), "name": f"cube{k}"}) for k, c in enumerate(cubes)]
        write_bytes(path, encode_multipart_cubes([images.exr_cube_chain(c) for c in cubes],
                                                 exr_pixel_type(format), parts))
    else:
        raise UsageError(f"{path}: a cube map is written as .dds or .exr, not {ext or 'no extension'}")


def exr_pixel_type(format):
    if format in ("rgba32f", "float", "rg32f"):
        return "float"
    if format in ("rgba16f", "half", "rg16f"):
        return "half"
    raise UsageError(f"--format {format} is a DDS format; OpenEXR holds rgba16f (half) or rgba32f (float)")


def write_environment(path, env, layout, size, format="rgba16f", dds_header="dx10",
                      attributes=None):
    """Reproject `env` and write it in `layout` (cube, latlong, hcross, vcross, hstrip, vstrip).
    size: face size for cube layouts, width for latlong (None: keep the source resolution)."""
    if layout == "latlong":
        width = size or (env.pixels.shape[1] if env.kind == "latlong" else 4 * env.pixels.shape[1])
        return _write_flat(path, env.latlong(width), format, dds_header, attributes)
    n = size or (env.pixels.shape[1] if env.kind == "cube" else max(1, env.pixels.shape[1] // 4))
    faces = env.cube(n)
    if layout == "cube":
        return write_cube(path, [[faces]], format, dds_header, attributes)
    if layout not in layouts.CUBE_LAYOUTS:
        raise UsageError(f"unknown layout {layout!r}; use cube, latlong, "
                         f"{', '.join(layouts.CUBE_LAYOUTS)}")
    return _write_flat(path, layouts.layout_from_faces(faces, layout), format, dds_header, attributes)


def _write_flat(path, img, format, dds_header, attributes):
    """One 2D image as a DDS texture or an EXR/HDR/PNG file."""
    ext = _ext(path)
    if ext == ".dds":
        return write_bytes(path, dds.encode_dds([img[None]], format, cube=False,
                                                legacy=(dds_header == "legacy")))
    return images.write_image(path, img, exr_pixel_type(format) if ext == ".exr" else "float",
                              attributes)


# --------------------------------------------------------------------------- inspecting

def _stats(arr):
    """Per-channel min/max/mean over finite values, and NaN/Inf/negative counts."""
    flat = arr.reshape(-1, arr.shape[-1]).astype(np.float64)
    finite = np.isfinite(flat)
    channels = []
    for c in range(flat.shape[1]):
        v = flat[finite[:, c], c]
        channels.append({
            "min": float(v.min()) if v.size else None,
            "max": float(v.max()) if v.size else None,
            "mean": float(v.mean()) if v.size else None,
        })
    return {"channels": channels, "nan": int(np.isnan(flat).sum()),
            "inf": int(np.isinf(flat).sum()), "negative": int((flat < 0).sum())}


def inspect_file(path):
    """What `envbake info` reports about one file, as a dict."""
    path = os.fspath(path)
    info = {"file": path}
    if _ext(path) == ".dds" and "{face}" not in path:
        d = dds.read_dds(path)
        info.update(container="dds", format=d.format,
                    header="legacy" if d.legacy_header else "dx10",
                    layout="cube" if d.cube else "2d", width=d.width, height=d.height,
                    levels=len(d.levels), array_size=d.array_size,
                    level_sizes=[[lv.shape[2], lv.shape[1]] for lv in d.levels])
        info.update(_stats(d.levels[0]))
        if not d.cube and d.array_size == 1:
            try:
                info["environment_layout"] = layouts.detect_layout(d.width, d.height, path)
            except InputError:
                pass
        return info
    if "{face}" in path:
        kind, pixels, layout = _read_raw(path)
        info.update(container="faces", format="float", layout=layout, width=pixels.shape[2],
                    height=pixels.shape[1], levels=1)
        info.update(_stats(pixels))
        return info
    img = images.read_image(path, all_levels=True)
    top = img.pixels
    info.update(container=img.format, format=img.pixel_type, channels=list(img.channels),
                width=top.shape[1], height=top.shape[0], parts=len(img.mips),
                levels=len(img.mips[0]),
                level_sizes=[[lv.shape[1], lv.shape[0]] for lv in img.mips[0]])
    if img.cube_env:
        info["layout"] = "exr-cube"
        if "envbake:levels" in img.attributes:
            info["roughness_levels"] = int(img.attributes["envbake:levels"])
    else:
        try:
            info["layout"] = layouts.detect_layout(top.shape[1], top.shape[0], path)
        except InputError:
            info["layout"] = "image"
    info.update(_stats(np.concatenate([m[0].reshape(-1, top.shape[-1]) for m in img.mips])))
    envbake_attrs = {k: v for k, v in img.attributes.items() if k.startswith("envbake:")}
    if envbake_attrs:
        info["envbake"] = {k: (list(v) if isinstance(v, tuple) else v)
                           for k, v in envbake_attrs.items()}
    return info


def write_lut(path, lut, format="rg16f", dds_header="dx10", multiscatter=False):
    """Write a BRDF LUT (N, N, 2 or 3): .exr float32, .dds rg16f/rg32f (rgba with a third
    channel), .png 16-bit RGB (B = 0 without the cloth term; values clamp to [0, 1])."""
    ext = _ext(path)
    layout = "R = bias, G = scale + bias" if multiscatter else "R = scale, G = bias"
    attributes = {"envbake:kind": "split-sum BRDF LUT", "envbake:channels": layout
                  + (", B = Charlie sheen DFG" if lut.shape[2] == 3 else ""),
                  "envbake:axes": "column = NoV (c+.5)/N, row 0 first = roughness (r+.5)/N, alpha = roughness^2"}
    if ext == ".dds":
        if lut.shape[2] == 3:
            format = {"rg16f": "rgba16f", "rg32f": "rgba32f"}.get(format, format)
        elif format not in dds.WRITABLE_LUT:
            raise UsageError(f"--format {format} is not a LUT format; use rg16f or rg32f")
        write_bytes(path, dds.encode_dds([lut[None]], format, cube=False,
                                         legacy=(dds_header == "legacy")))
    elif ext == ".exr":
        images.write_image(path, lut, "float", attributes)
    elif ext == ".png":
        rgb = np.zeros(lut.shape[:2] + (3,), np.float32)
        rgb[..., :lut.shape[2]] = lut
        images.write_image(path, np.clip(rgb, 0, 1), "uint16")
    else:
        raise UsageError(f"{path}: a LUT is written as .exr, .dds or .png, not {ext or 'no extension'}")
