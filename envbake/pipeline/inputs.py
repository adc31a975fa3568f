"""Environments in: which file holds what, checked to make sense as an environment.

Decoding lives in io/ (images.py through OpenImageIO, dds.py); this module dispatches on the
file, cuts crosses and strips into faces, refuses or repairs bad texels and converts colour.
A latlong larger than the outputs need is read in strips and halved as it comes
(load_environment's working_size).
"""
import contextlib
import logging
import os

import numpy as np

from ..config import MIN_WORKING_WIDTH, STRIP_ROWS
from ..sphere.environment import Environment
from ..errors import InputError, UsageError
from ..io import babylon_env, dds, gltf_ibl, images, ktx1, ktx2, layouts, strips
from ..io.formats import FORMATS
from ..lighting import colour
from ..sphere.frames import frame_matrix
from ..sphere.geometry import FACE_SHORT
from ..sphere.resample import MAX_SOURCE_RATIO, downsample_latlong, from_openexr_latlong

log = logging.getLogger("envbake")
GPU_CONTAINERS = {".dds": dds.read_dds, ".ktx2": ktx2.read_ktx2}


def _env_levels(path):
    with open(path, "rb") as f:
        return babylon_env.decode_env(f.read(), path)[1]


# the cube chains of engine targets: Filament's KTX1, Babylon.js's .env, a glTF's
# EXT_lights_image_based light
ENGINE_CUBES = {".ktx": lambda path: ktx1.read_ktx1(path).levels, ".env": _env_levels,
                ".glb": lambda path: gltf_ibl.read_light(path)[1],
                ".gltf": lambda path: gltf_ibl.read_light(path)[1]}


def extension(path):
    return os.path.splitext(os.fspath(path))[1].lower()


def as_rgb(pixels):
    """Keep R, G, B of (..., C) texels: alpha dropped, one channel repeated, two padded."""
    c = pixels.shape[-1]
    if c >= 3:
        return np.ascontiguousarray(pixels[..., :3], np.float32)
    if c == 1:
        return np.ascontiguousarray(np.repeat(pixels, 3, axis=-1), np.float32)
    return np.ascontiguousarray(
        np.concatenate([pixels, np.zeros(pixels.shape[:-1] + (1,), pixels.dtype)], -1), np.float32)


def texel_counts(pixels):
    """Counts of NaN, +-Inf and negative texel values."""
    return (int(np.isnan(pixels).sum()), int(np.isinf(pixels).sum()),
            int((pixels < 0).sum()))


def sanitize_pixels(pixels, source, sanitize=False):
    """Refuse NaN/Inf (or with `sanitize`, replace them and negatives with 0, and say how many);
    clamp stray negatives to 0 with a warning, as radiance cannot be negative."""
    counts = texel_counts(pixels)
    pixels = _repaired(pixels, counts)
    _report(counts, source, sanitize)
    return pixels


def _repaired(pixels, counts):
    """NaN, Inf and negative texel values (given their counts) replaced with 0."""
    if any(counts):
        return np.where(np.isfinite(pixels) & (pixels > 0), pixels, 0).astype(np.float32)
    return pixels


def _report(counts, source, sanitize):
    """The refusal or warning sanitize_pixels gives for these counts of bad texel values."""
    nan, inf, neg = counts
    if (nan or inf) and not sanitize:
        raise InputError(f"{source}: {nan} NaN and {inf} Inf texel values; fix the file or "
                         "pass --sanitize to replace them (and negative values) with 0")
    if nan or inf or neg:
        if sanitize:
            log.warning("%s: replaced %d NaN, %d Inf and %d negative texel values with 0",
                        source, nan, inf, neg)
        else:
            log.warning("%s: clamped %d negative texel values to 0 (radiance cannot be negative)",
                        source, neg)


def _in_space(pixels, input_space, working_space):
    pixels = colour.convert(pixels, input_space, working_space)
    if input_space is not None or working_space is not None:
        pixels = np.maximum(pixels, 0)       # out-of-gamut colours have no negative radiance
    return np.ascontiguousarray(pixels, np.float32)


def _environment_from_image(img, source):
    """An environment from one 2D image: a latlong, cross or strip by its aspect ratio."""
    h, w = img.shape[:2]
    layout = layouts.detect_layout(w, h, source)
    if layout == "latlong":
        if layouts.near_latlong(w, h):
            log.warning("%s: %dx%d is not exactly 2:1; read as a latlong all the same (a latlong's "
                        "mapping does not need 2:1: each texel is where its row and column say)",
                        source, w, h)
        return "latlong", img, layout
    return "cube", layouts.faces_from_layout(img, layout), layout


def read_raw(path):
    """(kind, pixels, layout, lattice, integer) of any supported environment file, without
    validation of its texels; `integer`: the file stores LDR integer texels (8- or 16-bit
    PNG, JPEG, TIFF; BC1-BC5, BC7), read as stored in 0..1 (load_environment decodes them). OpenEXR files mean what OpenEXR says: a cube env map holds
    OpenEXR's faces ('exr' lattice), a latlong env map OpenEXR's latlong (resampled once onto
    envbake's); other images are latlongs, crosses or strips by their aspect ratio."""
    path = os.fspath(path)
    if "{face}" in path:
        faces = []
        for short in FACE_SHORT:
            name = path.replace("{face}", short)
            img = images.read_image(name)
            shape = img.pixels.shape
            if shape[0] != shape[1] or (faces and shape[:2] != faces[0].shape[:2]):
                raise InputError(f"{name}: face is {shape[1]}x{shape[0]}; all six faces "
                                 "must be square and of one size")
            faces.append(as_rgb(img.pixels))
            integer = img.integer
        return ("cube", np.stack(faces), "faces", "gl", integer)
    if extension(path) in ENGINE_CUBES:            # Filament's KTX1, Babylon.js's .env: level 0
        return ("cube", ENGINE_CUBES[extension(path)](path)[0], f"{extension(path)[1:]}-cube", "gl",
                False)
    if extension(path) in GPU_CONTAINERS:
        d = GPU_CONTAINERS[extension(path)](path)
        name = extension(path)[1:]
        integer = FORMATS[d.format].integer
        if d.cube:
            return ("cube", as_rgb(d.levels[0][:6]), f"{name}-cube", "gl", integer)
        return _environment_from_image(as_rgb(d.levels[0][0]), path) + ("gl", integer)
    img = images.read_image(path)
    pixels = as_rgb(img.pixels)
    if img.envmap == "cube":
        n = pixels.shape[1]
        if pixels.shape[0] != 6 * n:
            raise InputError(f"{path}: an OpenEXR cube env map (envmap = cube) must be a 1x6 "
                             f"strip of square faces, and its data window is "
                             f"{pixels.shape[1]}x{pixels.shape[0]}")
        return ("cube", pixels.reshape(6, n, n, 3), "exr-cube", "exr", img.integer)
    if img.envmap == "latlong":
        kind, pixels, layout = _environment_from_image(pixels, path)
        if kind != "latlong":
            raise InputError(f"{path}: an OpenEXR latlong env map (envmap = latlong) must be "
                             f"2:1, not {pixels.shape[1]}x{pixels.shape[0]}")
        return ("latlong", from_openexr_latlong(pixels), "exr-latlong", "gl", img.integer)
    return _environment_from_image(pixels, path) + ("gl", img.integer)


def working_halvings(width, height, working_size):
    """How many times a latlong is halved as it is read for outputs whose largest cube face
    is `working_size` (None: never): while it stays at least MIN_WORKING_WIDTH wide and the
    resampling to that face would halve it anyway (resample.reduced_latlong, whose halvings
    these are), so every output is the same as from the whole image."""
    halvings = 0
    if working_size is None:
        return 0
    while (width % 2 == 0 and height % 2 == 0 and width // 2 >= MIN_WORKING_WIDTH
           and width * height > MAX_SOURCE_RATIO * 6 * working_size * working_size):
        width, height, halvings = width // 2, height // 2, halvings + 1
    return halvings


def _halved(pixels, halvings, row0=0, height=None):
    """Rows row0 .. of a latlong `height` rows tall, halved `halvings` times (exact 2 x 2 means)."""
    height = pixels.shape[0] if height is None else height
    for _ in range(halvings):
        pixels = downsample_latlong(pixels, row0, height)
        row0, height = row0 // 2, height // 2
    return pixels


def _read_latlong_in_strips(rows, halvings, sanitize, input_space, working_space, strip_rows,
                            transfer):
    """A latlong file read STRIP_ROWS rows at a time, each strip treated as load_environment
    treats a whole image (RGB, bad texels, transfer, colour space) and halved `halvings` times:
    peak memory one strip and the halved image, the same bits as the whole image halved."""
    step = max(strip_rows // (1 << halvings), 1) << halvings
    counts = np.zeros(3, np.int64)
    parts = []
    for y0 in range(0, rows.height, step):
        strip = as_rgb(rows.read(y0, min(rows.height, y0 + step)))
        found = texel_counts(strip)
        counts += found
        parts.append(_halved(_in_space(_decoded(_repaired(strip, found), transfer), input_space,
                                       working_space), halvings, y0, rows.height))
        del strip
    _report(tuple(int(c) for c in counts), rows.path, sanitize)
    return np.ascontiguousarray(np.concatenate(parts), np.float32)


def _strip_source(rows, working_size):
    """Halvings a file's plain latlong gets when read in strips, or 0 (read it whole)."""
    if rows is None or rows.envmap is not None or rows.width != 2 * rows.height:
        return 0
    return working_halvings(rows.width, rows.height, working_size)


def load_environment(path, sanitize=False, input_space=None, working_space=None, rotate=0.0,
                     up="y", mirror=None, input_transfer=None, working_size=None, strip_rows=None):
    """Read an environment map: latlong .exr/.hdr, a cross or strip image, an OpenEXR cube env
    map, a DDS or KTX2 cube map or 2D texture, or six face files given as a pattern with '{face}'
    (px nx py ny pz nz). Returns an Environment in `working_space` (default linear sRGB),
    turned into the world frame by rotate/up/mirror (sphere/frames.py; exact, no
    resampling). Integer (LDR) files are decoded from sRGB to linear, with one warning that
    they hold no highlight above 1; input_transfer 'linear' or 'srgb' says how instead
    (Environment.transfer records it). working_size: the largest cube face the caller makes
    from it; a latlong wider than any output needs is then halved by exact 2 x 2 means as it
    is read (working_halvings), in strips of `strip_rows` rows (default STRIP_ROWS; 0: read
    whole, then halved), so a huge input never is in memory whole."""
    frame = frame_matrix(rotate, up, mirror)
    strip_rows = STRIP_ROWS if strip_rows is None else strip_rows
    path = os.fspath(path)
    requested = check_transfer(input_transfer)
    image = (working_size is not None and strip_rows and "{face}" not in path
             and extension(path) not in ENGINE_CUBES and extension(path) not in GPU_CONTAINERS)
    with strips.open_rows(path) if image else contextlib.nullcontext() as rows:
        halvings = _strip_source(rows, working_size)
        if halvings:
            kind, layout, lattice, integer = "latlong", "latlong", "gl", rows.integer
            transfer = requested or ("srgb" if integer else "linear")
            pixels = _read_latlong_in_strips(rows, halvings, sanitize, input_space, working_space,
                                             strip_rows, transfer)
    if not halvings:
        kind, pixels, layout, lattice, integer = read_raw(path)
        transfer = requested or ("srgb" if integer else "linear")
        pixels = sanitize_pixels(pixels, path, sanitize)
        pixels = _in_space(_decoded(pixels, transfer), input_space, working_space)
        halvings = (working_halvings(pixels.shape[1], pixels.shape[0], working_size)
                    if kind == "latlong" else 0)
        pixels = _halved(pixels, halvings)
    if integer:
        log.warning("%s: an LDR image (integer texels): nothing in it is brighter than 1, so it "
                    "has no highlights (no sun) to light with; %s", path,
                    "decoded from sRGB to linear (--input-transfer linear: its values as they are)"
                    if transfer == "srgb" else "its values taken as linear (--input-transfer linear)")
    return Environment(kind=kind, pixels=np.ascontiguousarray(pixels, np.float32),
                       source=path, layout=layout,
                       colour_space=colour.canonical_name(working_space), lattice=lattice,
                       frame=frame, transfer=transfer, halvings=halvings)


def _decoded(pixels, transfer):
    """Linear radiance from texels stored with `transfer` ('srgb': the sRGB curve undone)."""
    return colour.srgb_to_linear(pixels) if transfer == "srgb" else pixels


def check_transfer(transfer):
    """None, or 'linear' / 'srgb' (any case); UsageError otherwise."""
    if transfer is None:
        return None
    if str(transfer).lower() not in colour.TRANSFERS:
        raise UsageError(f"--input-transfer {transfer!r}: use linear or srgb")
    return str(transfer).lower()


def read_cube_levels(path, cube=0):
    """(levels [(6, n, n, 3), ...], lattice) of a cube-map file with its MIP chain: cube `cube`
    of a DDS or KTX2 cube map (array), or part `cube` of an OpenEXR cube env map up to its
    `envbake:levels` (the roughness levels; the whole chain without the attribute)."""
    path = os.fspath(path)
    if extension(path) in ENGINE_CUBES:            # an engine target's cube (one, row 0 first)
        return ENGINE_CUBES[extension(path)](path), "gl"
    if extension(path) in GPU_CONTAINERS:
        d = GPU_CONTAINERS[extension(path)](path)
        if not d.cube:
            raise InputError(f"{path}: not a cube map (a 2D texture)")
        if not 0 <= cube < d.levels[0].shape[0] // 6:
            raise InputError(f"{path}: holds {d.levels[0].shape[0] // 6} cube(s), not cube {cube}")
        return [np.ascontiguousarray(as_rgb(lv[6 * cube:6 * cube + 6])) for lv in d.levels], "gl"
    img = images.read_image(path, all_levels=True)
    if img.envmap != "cube":
        raise InputError(f"{path}: not a cube map; envbake reads cube mip chains from DDS, KTX2 "
                         "and OpenEXR cube env maps (envmap = cube)")
    if not 0 <= cube < len(img.mips):
        raise InputError(f"{path}: holds {len(img.mips)} part(s), not cube {cube}")
    count = img.attributes.get("envbake:levels")
    count = count if isinstance(count, int) and count >= 1 else len(img.mips[cube])
    levels = []
    for lv in img.mips[cube][:count]:
        n = lv.shape[1]
        if lv.shape[0] != 6 * n:
            break                        # the non-cube tail of OpenEXR's chain (1x3, 1x1)
        levels.append(np.ascontiguousarray(as_rgb(lv).reshape(6, n, n, 3)))
    return levels, "exr"


def read_table(path):
    """(H, W, C) float32: the top level of a 2D table file (a LUT, an LTC table) in a DDS,
    a KTX2 or an image."""
    ext = extension(path)
    table = GPU_CONTAINERS[ext](path).levels[0][0] if ext in GPU_CONTAINERS else \
        images.read_image(path).pixels
    return np.ascontiguousarray(table, np.float32)


def ltc_pair(path):
    """The two files LTC tables named by `path` are: X.ext means X_1.ext and X_2.ext, and
    X_1.ext or X_2.ext name their pair."""
    stem, ext = os.path.splitext(os.fspath(path))
    stem = stem[:-2] if stem.endswith(("_1", "_2")) else stem
    return f"{stem}_1{ext}", f"{stem}_2{ext}"


def read_ltc_tables(path):
    """The two LTC tables (N, N, 4) named by `path` (ltc_pair; .dds, .ktx2 or .exr)."""
    names = ltc_pair(path)
    tables = []
    for name in names:
        table = read_table(name)
        if table.ndim != 3 or table.shape[0] != table.shape[1] or table.shape[2] < 4 or table.shape[0] < 2:
            raise InputError(f"{name}: an LTC table is N x N with four channels, not "
                             f"{'x'.join(map(str, table.shape))}; write one with `envbake ltc`")
        tables.append(np.ascontiguousarray(table[..., :4]))
    if tables[0].shape != tables[1].shape:
        raise InputError(f"{names[0]} and {names[1]} differ in size")
    return tuple(tables)


def is_ltc_path(path):
    """Whether `path` names LTC tables (X_1/X_2 files beside it)."""
    return all(os.path.exists(name) for name in ltc_pair(path)) and not os.path.isdir(path)
