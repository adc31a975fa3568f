"""Cube maps, LUTs and images out, the container chosen by the file's extension.

Encoding lives in io/; this module picks the container, checks that the pixel format fits
what is written and that cube faces come on the container's lattice (OpenEXR's own for .exr,
the OpenGL table for DDS and KTX2: `lattice_for`), and computes the one thing a container
needs that is not a roughness level: the tail of an OpenEXR cube's MIP chain, which OpenEXR
requires down to 1 x 1.
"""
import os

import numpy as np

from ..errors import UsageError
from ..io import dds, images, ktx2, layouts
from ..io.atomic import write_bytes
from ..io.formats import CUBE_FORMATS, LUT_FORMATS
from ..sphere.resample import Source, to_cube
from . import conventions
from .inputs import extension


def _input_files(inputs):
    for path in inputs:
        path = os.fspath(path)
        if "{face}" in path:
            yield from (path.replace("{face}", s) for s in ("px", "nx", "py", "ny", "pz", "nz"))
        else:
            yield path


def refuse_inputs(outputs, inputs):
    """UsageError when writing `outputs` would replace one of the `inputs` (the same file by
    any name)."""
    for out in outputs:
        for src in _input_files(inputs):
            if os.path.exists(out) and os.path.exists(src) and os.path.samefile(out, src):
                raise UsageError(f"{out}: is an input of this command; envbake never writes "
                                 "over its input (choose another -o/--output)")


def exr_pixel_type(format):
    if format in ("rgba32f", "float", "rg32f"):
        return "float"
    if format in ("rgba16f", "half", "rg16f"):
        return "half"
    raise UsageError(f"--pixel-format {format} is a GPU format (DDS, KTX2); OpenEXR holds rgba16f "
                     "(half) or rgba32f (float)")


def lattice_for(path):
    """The lattice a cube container stores: 'exr' for OpenEXR cube env maps, else 'gl'."""
    return "exr" if extension(path) == ".exr" else "gl"


def exr_cube_chain(levels):
    """The whole OpenEXR MIP chain of 1 x 6 face strips for cube levels [(6, n, n, C), ...] on
    OpenEXR's lattice: the given levels, then the roughest level area-resampled to half the
    face down to 1x1 faces, then the non-cube tail 1x3 and 1x1 (averages of the strip above)."""
    strips = [np.ascontiguousarray(lv.reshape(6 * lv.shape[1], lv.shape[2], lv.shape[3]))
              for lv in levels]
    last = np.ascontiguousarray(levels[-1][..., :3], np.float32)
    while last.shape[1] > 1:
        last = to_cube(Source("cube", last, "exr"), last.shape[1] // 2, "exr")
        strips.append(last.reshape(6 * last.shape[1], last.shape[2], last.shape[3]))
    s = strips[-1]                                   # 6 x 1
    s3 = 0.5 * (s[0::2] + s[1::2])                   # 3 x 1
    strips.append(s3.astype(np.float32))
    strips.append(s3.mean(axis=0, keepdims=True).astype(np.float32))
    return strips


def _ktx2_metadata(attributes, levels=None):
    """KTX2 key/values: envbake's attributes (strings), how many levels carry roughness, and
    the conventions line of manifest.json."""
    pairs = {k: str(v) for k, v in (attributes or {}).items() if k.startswith("envbake:")}
    if levels is not None:
        pairs["envbake:levels"] = str(levels)
    pairs["envbake:conventions"] = conventions.one_line()
    return pairs


def _primaries(attributes):
    return ktx2.PRIMARIES.get(str((attributes or {}).get("envbake:colour_space", "sRGB")), 0)


def write_cube(path, cubes, format="rgba16f", dds_header="dx10", attributes=None,
               part_attributes=None, lattice="gl", bc6h_quality="basic", supercompress=None):
    """Write cube mip chains (a list of cubes, each a list of (6, n, n, C) levels) to one .dds
    or .ktx2 (a cube map, or a cube-map array for several) or .exr (OpenEXR cube env map, one
    part per cube). format: a pixel format of io/formats.py (for EXR: rgba16f -> half,
    rgba32f -> float). `lattice` says which texel directions the faces were computed at; it
    must be the container's (`lattice_for(path)`): envbake computes OpenEXR cubes at
    OpenEXR's own directions rather than flipping faces made for OpenGL. supercompress:
    "zstd" Zstandard-supercompresses a KTX2's levels."""
    ext = extension(path)
    if supercompress and ext != ".ktx2":
        raise UsageError(f"--supercompress {supercompress}: only KTX2 files are supercompressed, "
                         f"not {ext}; use --container ktx2")
    if ext not in (".dds", ".ktx2", ".exr"):
        raise UsageError(f"{path}: a cube map is written as .dds, .ktx2 or .exr, not "
                         f"{ext or 'no extension'}")
    if lattice != lattice_for(path):
        raise UsageError(f"{path}: faces computed on the {lattice!r} lattice cannot go into a "
                         f"{ext} cube, which holds the {lattice_for(path)!r} lattice; compute them "
                         f"with lattice={lattice_for(path)!r}")
    if ext in (".dds", ".ktx2") and format not in CUBE_FORMATS:
        raise UsageError(f"--pixel-format {format} cannot hold a cube map; use one of "
                         f"{', '.join(CUBE_FORMATS)}")
    levels = [np.concatenate([c[m] for c in cubes]) for m in range(len(cubes[0]))]
    if ext == ".dds":
        write_bytes(path, dds.encode_dds(levels, format, cube=True, legacy=(dds_header == "legacy"),
                                         target=path, bc6h_quality=bc6h_quality))
    elif ext == ".ktx2":
        sources = [p.get("envbake:source") for p in (part_attributes or []) if p.get("envbake:source")]
        attrs = dict(attributes or {}, **({"envbake:source": ", ".join(sources)} if sources else {}))
        write_bytes(path, ktx2.encode_ktx2(levels, format, cube=True, array=len(cubes) > 1,
                                           key_values=_ktx2_metadata(attrs, len(cubes[0])),
                                           target=path, bc6h_quality=bc6h_quality,
                                           primaries=_primaries(attributes),
                                           supercompress=supercompress))
    elif len(cubes) == 1:
        attrs = dict(attributes or {}, **(part_attributes or [{}])[0])
        attrs["envbake:levels"] = len(cubes[0])
        images.write_exr_cube(path, exr_cube_chain(cubes[0]), exr_pixel_type(format), attrs)
    else:
        # an array: one part per cube (OpenImageIO cannot write MIP levels into parts)
        from ..io.exr_multipart import encode_multipart_cubes
        parts = [dict(attributes or {}, **((part_attributes or [{}] * len(cubes))[k]),
                      **{"envbake:levels": len(c), "name": f"cube{k}"}) for k, c in enumerate(cubes)]
        write_bytes(path, encode_multipart_cubes([exr_cube_chain(c) for c in cubes],
                                                 exr_pixel_type(format), parts, target=path))


def write_environment(path, env, layout, size, format="rgba16f", dds_header="dx10",
                      attributes=None, bc6h_quality="basic"):
    """Reproject `env` and write it in `layout` (cube, latlong, hcross, vcross, hstrip, vstrip).
    size: face size for cube layouts, width for latlong (None: keep the source resolution)."""
    if layout == "latlong":
        width = size or (env.pixels.shape[1] if env.kind == "latlong" else 4 * env.pixels.shape[1])
        return write_flat(path, env.latlong(width), format, dds_header, attributes, bc6h_quality)
    n = size or (env.pixels.shape[1] if env.kind == "cube" else max(1, env.pixels.shape[1] // 4))
    if layout == "cube":
        lattice = lattice_for(path)
        return write_cube(path, [[env.cube(n, lattice)]], format, dds_header, attributes,
                          lattice=lattice, bc6h_quality=bc6h_quality)
    faces = env.cube(n)
    if layout not in layouts.CUBE_LAYOUTS:
        raise UsageError(f"unknown layout {layout!r}; use cube, latlong, "
                         f"{', '.join(layouts.CUBE_LAYOUTS)}")
    return write_flat(path, layouts.layout_from_faces(faces, layout), format, dds_header, attributes,
                      bc6h_quality)


def write_flat(path, img, format, dds_header, attributes, bc6h_quality="basic"):
    """One 2D image as a DDS or KTX2 texture or an EXR/HDR/PNG file."""
    ext = extension(path)
    if ext == ".dds":
        return write_bytes(path, dds.encode_dds([img[None]], format, cube=False,
                                                legacy=(dds_header == "legacy"), target=path,
                                                bc6h_quality=bc6h_quality))
    if ext == ".ktx2":
        return write_bytes(path, ktx2.encode_ktx2([img[None]], format, key_values=_ktx2_metadata(attributes),
                                                  target=path, bc6h_quality=bc6h_quality,
                                                  primaries=_primaries(attributes)))
    return images.write_image(path, img, exr_pixel_type(format) if ext == ".exr" else "float",
                              attributes)


def write_lut(path, lut, format="rg16f", dds_header="dx10", multiscatter=False):
    """Write a BRDF LUT (N, N, 2 or 3): .exr float32, .dds rg16f/rg32f (rgba with a third
    channel), .png 16-bit RGB (B = 0 without the cloth term; values clamp to [0, 1])."""
    ext = extension(path)
    layout = "R = bias, G = scale + bias" if multiscatter else "R = scale, G = bias"
    attributes = {"envbake:kind": "split-sum BRDF LUT", "envbake:channels": layout
                  + (", B = Charlie sheen DFG" if lut.shape[2] == 3 else ""),
                  "envbake:axes": "column = NoV (c+.5)/N, row 0 first = roughness (r+.5)/N, alpha = roughness^2"}
    if ext in (".dds", ".ktx2"):
        if lut.shape[2] == 3:
            format = {"rg16f": "rgba16f", "rg32f": "rgba32f"}.get(format, format)
        if format not in LUT_FORMATS:
            raise UsageError(f"--pixel-format {format} is not a LUT format; use rg16f or rg32f")
        if ext == ".dds":
            write_bytes(path, dds.encode_dds([lut[None]], format, cube=False,
                                             legacy=(dds_header == "legacy"), target=path))
        else:
            write_bytes(path, ktx2.encode_ktx2([lut[None]], format, key_values=_ktx2_metadata(attributes),
                                               target=path, primaries=0))
    elif ext == ".exr":
        images.write_image(path, lut, "float", attributes)
    elif ext == ".png":
        rgb = np.zeros(lut.shape[:2] + (3,), np.float32)
        rgb[..., :lut.shape[2]] = lut
        images.write_image(path, np.clip(rgb, 0, 1), "uint16")
    else:
        raise UsageError(f"{path}: a LUT is written as .exr, .dds, .ktx2 or .png, not "
                         f"{ext or 'no extension'}")


LTC_TABLE_KINDS = (
    "LTC table 1 (Heitz et al. 2016): M^-1 / (M^-1)_11 as (x, y, z, w), "
    "M^-1 = [[x, 0, z], [0, 1, 0], [y, 0, w]]",
    "LTC table 2: (magnitude = directional albedo with F = 1, Fresnel term, 0, "
    "horizon-clipped sphere form factor)",
)
LTC_AXES = ("column a: perceptual roughness a/(N-1), alpha = roughness^2; row t (row 0 first): "
            "sqrt(1 - NoV) = t/(N-1); sample at uv = (roughness, sqrt(1 - NoV)) (N-1)/N + 0.5/N")


def ltc_paths(path):
    """The two files an LTC output path names: <stem>_1<ext> and <stem>_2<ext>."""
    stem, ext = os.path.splitext(os.fspath(path))
    return f"{stem}_1{ext}", f"{stem}_2{ext}"


def table_extension(path, what):
    """The extension of a table texture's path (.dds, .ktx2 or .exr); UsageError naming
    `what` for any other."""
    ext = extension(path)
    if ext not in (".dds", ".ktx2", ".exr"):
        raise UsageError(f"{path}: {what} written as .dds, .ktx2 or .exr, not "
                         f"{ext or 'no extension'}")
    return ext


def write_ltc(path, tables, format="rgba32f"):
    """Write the two LTC tables (N, N, 4) as <stem>_1 and <stem>_2 (.dds, .ktx2 or .exr, as
    Heitz's ltc_1/ltc_2 and three.js's LTC_MAT_1/2): the two textures a shader binds.
    Returns the two paths."""
    ext = table_extension(path, "LTC tables are")
    if format not in ("rgba32f", "rgba16f"):
        raise UsageError(f"--pixel-format {format}: LTC tables are rgba32f or rgba16f")
    paths = ltc_paths(path)
    for target, table, kind in zip(paths, tables, LTC_TABLE_KINDS):
        attributes = {"envbake:kind": kind, "envbake:axes": LTC_AXES,
                      "envbake:brdf": "GGX, height-correlated Smith, cosine included, F = 1"}
        if ext == ".exr":
            images.write_image(target, table, exr_pixel_type(format), attributes)
        else:
            write_flat(target, table, format, "dx10", attributes)
    return paths


def multitap_path(lut_path, taps):
    """The multi-tap table written beside a LUT: <stem>_multitap<K><ext>."""
    stem, ext = os.path.splitext(os.fspath(lut_path))
    return f"{stem}_multitap{taps}{ext}"


def write_multitap(path, taps):
    """Write envbake's K-tap table as the shader's texture (lighting/multitap.py's
    TEXTURE_LAYOUT), rgba32f .dds/.ktx2 or float .exr; returns its manifest record."""
    from ..lighting.multitap import LEVELS, TEXTURE_LAYOUT, load_table, taps_texture
    ext = table_extension(path, "a multi-tap table is")
    table, record = load_table(taps)
    attributes = {"envbake:kind": f"multi-tap table, K = {taps}", "envbake:axes": TEXTURE_LAYOUT,
                  "envbake:levels": str(LEVELS)}
    tex = taps_texture(table)
    if ext == ".exr":
        images.write_image(path, tex, "float", attributes)
    else:
        write_flat(path, tex, "rgba32f", "dx10", attributes)
    return {"file": os.path.basename(path), "kind": "multitap", "taps": taps,
            "grid": int(table.shape[0]), "levels": LEVELS,
            "pixel_format": "float" if ext == ".exr" else "rgba32f", "layout": TEXTURE_LAYOUT,
            "tap": record["tap"]}


def light_texture_attributes(source, levels):
    """The metadata of a light-texture chain (lighting/light_texture.py): what each level
    holds, how a shader reads it."""
    from ..lighting import light_texture as lt
    return {"envbake:kind": "light texture chain (envbake light-texture)",
            "envbake:channels": "RGB = the filtered light, A = the filtered coverage; light = RGB / A",
            "envbake:filter": lt.FILTER, "envbake:widths": lt.WIDTHS, "envbake:border": lt.BORDER,
            "envbake:lookup": lt.LOOKUP, "envbake:levels": str(levels), "envbake:source": source,
            "envbake:colour_space": "sRGB (linear, Rec.709 primaries)"}


def write_light_texture(path, chain, format="rgba16f", source="<memory>"):
    """Write a light texture's chain [(h, w, 4), ...] as a 2D MIP-mapped .dds (with a
    <file>.json beside it: DDS has no metadata), .ktx2 or .exr (the whole chain to 1 x 1, as
    OpenEXR requires: the rule goes on past the levels asked for, `envbake:levels` says how
    many). Returns the paths written."""
    import json
    from ..lighting.light_texture import level_count, prefilter_light
    ext = table_extension(path, "a light texture is")
    if format not in ("rgba16f", "rgba32f"):
        raise UsageError(f"--pixel-format {format}: a light texture is rgba16f or rgba32f")
    attributes = light_texture_attributes(source, len(chain))
    if ext == ".exr":
        full = level_count(*chain[0].shape[:2])
        if len(chain) < full:
            light = chain[0][..., :3] / np.maximum(chain[0][..., 3:], 1e-30)
            chain = prefilter_light(light, full)
        images.write_exr_mipmapped(path, chain, exr_pixel_type(format), attributes)
        return [os.fspath(path)]
    levels = [np.ascontiguousarray(level, np.float32)[None] for level in chain]
    if ext == ".ktx2":
        write_bytes(path, ktx2.encode_ktx2(levels, format, key_values=attributes, target=path,
                                           primaries=1))
        return [os.fspath(path)]
    sidecar = os.fspath(path) + ".json"
    write_bytes(path, dds.encode_dds(levels, format, cube=False, target=path))
    write_bytes(sidecar, (json.dumps(attributes, indent=1) + "\n").encode())
    return [os.fspath(path), sidecar]
