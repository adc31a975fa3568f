"""`check`: a bake (envbake's or any other baker's) against the definitions of SPEC.md,
evaluated by brute force at a deterministic sample of texels.

Per texel the error is relative, on luminance (measure.py); each level reports the mean and
the 99th percentile, and passes when the mean is within the tolerance. The LUT, whose
values are fractions of F0 in [0, 1], reports the absolute error instead.

References, all in the world frame of the source with the frame options given, none of them
made with the baker's split, points, trees or samples (reference.py):
- specular level 0: the source's area average over each texel of the file's lattice (boxes
  where the source has at least as many texels, else its bilinear interpolant; 24 x 24
  sub-samples a texel); level i >= 1: P(r) at alpha = (i/(L-1))^2 summed directly over the source's texels;
- irradiance: E/pi by direct clamped-cosine sums over the source's texels (reference.py);
- SH: the projection of the source; both rows compared through the irradiance they evaluate
  to at 6 x 16 x 16 directions, `radiance` as (A_l/pi) L_lm and `irradiance` as stored against
  (A_l/pi) w_l L_lm with the file's window;
- the LUT: the split-sum integrals with 8192 samples per texel, in the file's layout (single
  or multiscatter, from the manifest).
When a check fails, or with detect=True, detection.py explains the difference as conventions.
"""
import json
import math
import os
from dataclasses import asdict, dataclass, field
from typing import Optional

import numpy as np

from ..errors import InputError, UsageError
from ..io import cesium_sh, gltf, gltf_ibl, images, playcanvas_atlas, sh_json
from ..lighting.colour import luminance_weights
from ..lighting.harmonics import cosine_lobe, band_of, irradiance_coefficients, project, sh_basis
from ..lighting.lut import brdf_lut, multiscatter_layout
from ..lighting.roughness import level_roughness
from ..lighting.specular import largest_face
from ..sphere.geometry import cube_directions, latlong_directions, texel_directions
from ..sphere.resample import Source, downsample_latlong, to_cube
from . import detection, reference
from .measure import relative_errors, sample_texels, summarise
from ..pipeline.baking import file_sha256
from ..pipeline.inputs import (GPU_CONTAINERS, extension, load_environment, read_cube_levels, read_raw,
                     read_table)

KINDS = ("specular", "irradiance", "sh", "lut")
MANIFEST_KINDS = {"specular": "specular", "irradiance": "irradiance", "sh": "sh", "brdf_lut": "lut",
                  "babylon_env": "specular", "gltf_light": "specular", "cesium_sh": "irradiance",
                  "playcanvas_atlas": "specular", "playcanvas_skybox": "specular"}
# engine files that are not cube maps: Cesium's SH rows, evaluated as its shader does on a
# cube of ENGINE_SH_SIZE (read_cube_file); PlayCanvas's equirect RGBP atlas and skybox
# (panorama_figures)
FORMS = ("cesium_sh", "playcanvas_atlas", "playcanvas_skybox")
PANORAMAS = ("playcanvas_atlas", "playcanvas_skybox")
ENGINE_SH_SIZE = 32
DEFAULT_SAMPLES = 512
DEFAULT_TOLERANCE = 3.0          # percent
# Level 0 holds the source itself, resampled: no lobe, no sampling, nothing to approximate
# but the area average. envbake's is within 0.02% of check's on the forest HDRI; point-
# splatted hot texels (a grid of 1, 2 or 3 columns of points a texel) measured 0.38%, a
# cube input blurred by (1, 6, 1)/8 about 15%.
LEVEL0_TOLERANCE = 0.25          # percent, at most --tolerance
# A glTF light's faces are 8-bit RGBD PNGs: Babylon.js's hold 8 bits of L^(1/4.84), which alone
# puts level 0 at 0.41-0.76% mean on the 18 photographed HDRIs (docs/engines-gltf.md)
LEVEL0_TOLERANCE_RGBD8 = 1.0     # percent, at most --tolerance
# BC6H's blocks alone put level 0 at 0.32% mean (sky_sun, 32^2 faces, ispc_texcomp)
LEVEL0_TOLERANCE_BC6H = 1.0      # percent, at most --tolerance
LUT_REFERENCE_SAMPLES = 8192


@dataclass
class LevelFigure:
    """One row of the table: a level of a cube map, the irradiance map, a set of SH rows or
    the LUT, and its error against the definition in percent."""
    file: str
    kind: str
    level: Optional[int]
    face_size: Optional[int]
    label: str                   # roughness, 'E/pi', 'radiance', 'irradiance', 'scale, bias'
    mean: float
    p99: float
    texels: int
    measure: str = "relative luminance"
    passed: bool = True
    tolerance: float = 0.0       # percent, what the mean is held to


@dataclass
class CheckResult:
    bake: str
    source: str
    tolerance: float
    samples: int
    figures: list = field(default_factory=list)       # [LevelFigure]
    findings: list = field(default_factory=list)      # [detection.Finding]
    passed: bool = True
    baked_with: Optional[list] = None   # the bake's options (its manifest's BakeOptions) as
                                        # `envbake bake` options; None for a single file

    def to_dict(self):
        return asdict(self)


@dataclass
class BakeFile:
    path: str
    name: str            # as shown in the table
    kind: str
    cube: int = 0        # which cube of an array (or object of an SH array)
    multiscatter: bool = False
    sh: Optional[tuple] = None     # (bands, window) of an irradiance map made from SH, or of a
                                   # glTF light's coefficients
    exponents: Optional[list] = None   # a Phong bake's exponent per level (--lobe phong)
    roughness: Optional[list] = None   # each level's perceptual roughness, as the manifest says
    frame: Optional[np.ndarray] = None # an engine target's frame F (engine = F @ envbake direction)
    level0_tolerance: float = LEVEL0_TOLERANCE   # percent (at most --tolerance)
    form: Optional[str] = None         # an engine's own form of the data (FORMS), else None


# --------------------------------------------------------------------------- what the bake holds

def _manifest_files(folder, source):
    path = os.path.join(folder, "manifest.json")
    try:
        with open(path, "rb") as f:
            manifest = json.loads(f.read().decode("utf-8"))
        outputs = manifest["outputs"]
        sources = manifest.get("sources", [])
    except FileNotFoundError:
        raise InputError(f"{folder}: a folder without manifest.json; give a bake folder or one "
                         "file of the bake (DDS, KTX2, EXR, SH JSON, LUT image)") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{path}: not an envbake manifest ({type(exc).__name__}); give one "
                         "file of the bake instead") from None
    cube = _cube_of_source(sources, source)
    frame = _target_frame(manifest, path)
    records = [out for out in outputs if isinstance(out, dict) and isinstance(out.get("file"), str)
               and out.get("kind") in MANIFEST_KINDS]
    files = []
    for out in records:
        kind = MANIFEST_KINDS[out["kind"]]
        files.append(BakeFile(os.path.join(folder, out["file"]), out["file"], kind, cube,
                              bool(out.get("multiscatter", False)),
                              _sh_of_irradiance(out, records, cube, path) if kind == "irradiance" else None,
                              _phong_of(out, path) if kind == "specular" else None,
                              _roughness_of(out) if kind == "specular" else None, frame,
                              form=out["kind"] if out["kind"] in FORMS else None,
                              level0_tolerance=LEVEL0_TOLERANCE_BC6H
                              if out.get("pixel_format") == "bc6h" else LEVEL0_TOLERANCE))
    if not files:
        raise InputError(f"{path}: lists no specular, irradiance, SH or LUT file")
    return files


def _sh_of_irradiance(record, records, cube, path):
    """(bands, window) when the manifest says the irradiance map evaluates SH rows."""
    if record.get("method") != "sh":
        return None
    if isinstance(record.get("window"), dict) and isinstance(record.get("bands"), int):
        return record["bands"], dict(record["window"])       # an engine target's own record
    sh = [out for out in records if out["kind"] == "sh"]
    try:
        window = sh[0]["window"]
        window = window[cube] if isinstance(window, list) else window
        return int(sh[0]["bands"]), dict(window)
    except (IndexError, KeyError, TypeError, ValueError):
        raise InputError(f"{path}: the irradiance map is made from SH but the SH record's bands "
                         "or window is missing") from None


def _phong_of(record, path):
    """The exponents of a Phong bake's levels (manifest: "lobe": "phong"), or None."""
    if record.get("lobe", "ggx") != "phong":
        return None
    try:
        return [float(level["exponent"]) for level in record["levels"]]
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: a Phong specular record without an exponent per level") from None


def _roughness_of(record):
    """The roughness per level a specular record lists (an engine target's mapping), or None
    (then level i of L holds i/(L-1))."""
    levels = record.get("roughness_per_level")
    if isinstance(levels, list) and all(isinstance(r, (int, float)) for r in levels):
        return [float(r) for r in levels]
    return None


def _target_frame(manifest, path):
    """The engine frame of a target bake's manifest (its `target` record), or None."""
    target = manifest.get("target")
    if target is None:
        return None
    try:
        frame = np.asarray(target["frame"], float)
    except (KeyError, TypeError, ValueError):
        frame = None
    if frame is None or frame.shape != (3, 3) or not np.isfinite(frame).all():
        raise InputError(f"{path}: a target record without a 3 x 3 frame")
    return frame


def _gltf_files(path):
    """The light of a glTF (EXT_lights_image_based) as two files to check, its specular chain
    and its coefficients, in the frame and mapping its envbake record names (a light envbake
    did not write: as Babylon.js's loader reads it)."""
    from ..pipeline import gltf_target, targets
    doc = gltf.read(path).doc
    index, light = gltf_ibl.find_light(doc, path)
    manifest = light.get("extras", {}).get("envbake")
    name = os.path.basename(path)
    if isinstance(manifest, dict):
        frame = _target_frame(manifest, path)
        outputs = [o for o in manifest.get("outputs", []) if isinstance(o, dict)]
        records = [o for o in outputs if o.get("kind") == "gltf_light"]
        roughness = _roughness_of(records[0]) if records else None
        sh = [o for o in outputs if o.get("kind") == "sh"]
        window = sh[0].get("window") if sh and isinstance(sh[0].get("window"), dict) else {"kind": "none"}
    else:                         # another tool's light: what Babylon.js's loader reads
        frame = np.asarray(targets.TARGETS["gltf"].frame, float)
        try:
            roughness = gltf_target.babylon_roughness(int(light["specularImageSize"]),
                                                      len(light["specularImages"]))
        except (KeyError, TypeError, ValueError, ZeroDivisionError):
            raise InputError(f"{path}: light {index} needs specularImageSize and at least two "
                             "levels of specularImages") from None
        window = {"kind": "none"}
    return [BakeFile(path, f"{name} specular", "specular", roughness=roughness, frame=frame,
                     level0_tolerance=LEVEL0_TOLERANCE_RGBD8),
            BakeFile(path, f"{name} irradianceCoefficients", "sh", sh=(3, window), frame=frame)]


def _cube_of_source(sources, source):
    """The index of `source` among a manifest's sources (by content), 0 when not listed."""
    if len(sources) <= 1 or "{face}" in source:
        return 0
    digest = file_sha256(source)
    for index, record in enumerate(sources):
        if isinstance(record, dict) and record.get("sha256") == digest:
            return index
    return 0


def _guess_kind(path):
    ext = extension(path)
    if ext == ".json":
        return "sh"
    if "{face}" in path:
        return "specular" if "{level}" in path else "irradiance"
    if ext in GPU_CONTAINERS:
        d = GPU_CONTAINERS[ext](path)
        if not d.cube:
            return "lut"
        return "specular" if len(d.levels) > 1 else "irradiance"
    img = images.read_image(path, all_levels=True)
    if img.envmap == "cube":
        return "specular" if len(img.mips[0]) > 1 and img.attributes.get("envbake:levels", 2) != 1 \
            else "irradiance"
    return "lut"


def bake_files(bake, source, kind=None):
    """The files of a bake to check: every file of a bake folder's manifest, or one file."""
    if kind is not None and kind not in KINDS:
        raise UsageError(f"--kind {kind!r}: use one of {', '.join(KINDS)}")
    bake = os.fspath(bake)
    if os.path.isdir(bake):
        files = [f for f in _manifest_files(bake, source) if kind in (None, f.kind)]
        if not files:
            raise InputError(f"{bake}: the manifest lists no {kind} file")
        return files
    if "{face}" not in bake and not os.path.exists(bake):
        raise InputError(f"{bake}: no such file or folder")
    if extension(bake) in gltf.EXTENSIONS:
        files = [f for f in _gltf_files(bake) if kind in (None, f.kind)]
        if not files:
            raise InputError(f"{bake}: a glTF light holds a specular chain and SH, not {kind}")
        return files
    return [BakeFile(bake, os.path.basename(bake) or bake, kind or _guess_kind(bake))]


def read_face_levels(pattern):
    """The levels of six face files per level: '{face}' (px nx py ny pz nz) and '{level}'
    (0, 1, ...) replaced, as cmgen's m{level}_{face}.exr; ([(6, n, n, 3)], 'gl')."""
    if "{level}" not in pattern:
        return [read_raw(pattern)[1]], "gl"
    levels = []
    while os.path.exists(pattern.replace("{level}", str(len(levels))).replace("{face}", "px")):
        levels.append(read_raw(pattern.replace("{level}", str(len(levels))))[1])
    if not levels:
        raise InputError(f"{pattern}: no file {pattern.replace('{level}', '0').replace('{face}', 'px')}")
    return levels, "gl"


def cesium_sh_cube(path, size=ENGINE_SH_SIZE):
    """Cesium's SH rows (NAME_sh.json) evaluated at every texel of a 'gl' cube as
    czm_sphericalHarmonics does: max(0, c0 + c1 y + c2 z + c3 x + c4 xy + c5 yz
    + c6 (3z^2 - 1) + c7 zx + c8 (x^2 - y^2))."""
    c, _ = cesium_sh.read(path)
    d = cube_directions(size).reshape(-1, 3)
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    terms = np.stack([np.ones_like(x), y, z, x, x * y, y * z, 3 * z * z - 1, z * x, x * x - y * y], 1)
    return np.maximum(terms @ c, 0.0).reshape(6, size, size, 3).astype(np.float32)


def read_cube_file(f):
    if f.form == "cesium_sh":
        return [cesium_sh_cube(f.path)], "gl"
    if "{face}" in f.path:
        return read_face_levels(f.path)
    return read_cube_levels(f.path, f.cube)


def read_lut(path):
    """(N, N, C >= 2) float32 of a LUT file (DDS, KTX2 or an image)."""
    table = read_table(path)
    if table.ndim != 3 or table.shape[0] != table.shape[1] or table.shape[2] < 2:
        raise InputError(f"{path}: a BRDF LUT is N x N with at least two channels, not "
                         f"{'x'.join(map(str, table.shape))}")
    return table


# --------------------------------------------------------------------------- the figures

class Reference:
    """The source, prepared once for every file of a bake: its texels as points for the
    specular definition (reference.py), level 0 per face size and lattice, the irradiance
    convolution, the SH projection."""

    def __init__(self, env):
        self.env = env
        self.weights = luminance_weights(env.colour_space)
        self._texels = reference.SourceTexels(env)
        self._level0 = {}

    def level0_cube(self, n, lattice):
        """Specular level 0 of face n on `lattice` (6, n, n, 3), whole (for detection.py)."""
        if (n, lattice) not in self._level0:
            self._level0[n, lattice] = to_cube(self.env, n, lattice)
        return self._level0[n, lattice]

    def level0(self, n, lattice, index):
        """Specular level 0 of face n on `lattice` at flat texel indices `index` (K, 3), by
        the sub-sampled definition (reference.level0)."""
        return reference.level0(self.env, n, lattice, index)

    def specular(self, dirs, alpha, exponent=0):
        return reference.specular(self._texels, dirs, alpha, exponent)

    def irradiance(self, dirs, sh=None):
        """E/pi at `dirs`: exact, or with sh = (bands, window) band-limited as an SH bake
        defines it, (A_l/pi) w_l L_lm of the source's projection."""
        if sh is None:
            return reference.irradiance(self._texels, dirs)
        bands, window = sh
        return sh_basis(bands, dirs) @ irradiance_coefficients(project(self.env, bands), window)


def specular_figures(f, levels, lattice, ref, samples):
    rows = []
    for level, faces in enumerate(levels):
        n = faces.shape[1]
        index = sample_texels(n, samples, level)
        dirs = texel_directions(index, n, lattice)
        values = faces.reshape(-1, 3)[index].astype(np.float64)
        if f.exponents is not None:            # a Phong bake: every level is a lobe
            if len(f.exponents) != len(levels):
                raise InputError(f"{f.path}: {len(levels)} levels, but the manifest gives "
                                 f"{len(f.exponents)} Phong exponents")
            expected = ref.specular(dirs, 0.0, f.exponents[level])
            label = f"n = {f.exponents[level]:g}"
            kind = "specular phong"
        else:
            if f.roughness is not None and len(f.roughness) != len(levels):
                raise InputError(f"{f.path}: {len(levels)} levels, but the manifest gives "
                                 f"{len(f.roughness)} roughness values")
            r = (f.roughness[level] if f.roughness is not None
                 else level_roughness("envbake", level, len(levels)))
            expected = (ref.level0(n, lattice, index) if level == 0
                        else ref.specular(dirs, r * r))
            label = f"{r:.3g}"
            kind = "specular"
        rows.append(LevelFigure(f.name, kind, level, n, label,
                                *summarise(relative_errors(values, expected, ref.weights)), len(index)))
    return rows


def irradiance_figures(f, levels, lattice, ref, samples):
    faces = levels[0]
    n = faces.shape[1]
    index = sample_texels(n, samples, 0)
    values = faces.reshape(-1, 3)[index].astype(np.float64)
    expected = ref.irradiance(texel_directions(index, n, lattice), f.sh)
    label = "E/pi" if f.sh is None else f"E/pi, {f.sh[0]}-band SH"
    return [LevelFigure(f.name, "irradiance", None, n, label,
                        *summarise(relative_errors(values, expected, ref.weights)), len(index))]


SH_CHECK_SIZE = 16


def _sh_rows(f):
    """(bands, radiance or None, irradiance, window) of an SH JSON file or of a glTF light's
    irradianceCoefficients (E/pi rows in envbake's basis, radiance unknown)."""
    if extension(f.path) not in gltf.EXTENSIONS:
        bands, radiance, irradiance, window, _ = sh_json.read(f.path, f.cube)
        return bands, radiance, irradiance, window
    from ..pipeline.gltf_target import irradiance_rows
    index, light = gltf_ibl.find_light(gltf.read(f.path).doc, f.path)
    convention = light.get("extras", {}).get("envbake", {}).get("target", {}).get("convention",
                                                                                     "babylon")
    try:
        irradiance = irradiance_rows(light["irradianceCoefficients"], convention)
    except (KeyError, TypeError, ValueError, InputError):
        raise InputError(f"{f.path}: light {index}'s irradianceCoefficients must be 9 rows of 3 "
                         "finite numbers") from None
    return 3, None, irradiance, f.sh[1]


def sh_figures(f, ref):
    """Rows for an SH JSON file (or a glTF light's coefficients), and how to detect its
    conventions."""
    bands, radiance, irradiance, window = _sh_rows(f)
    expected = project(ref.env, bands)
    basis = sh_basis(bands, cube_directions(SH_CHECK_SIZE).reshape(-1, 3))
    lobe = (cosine_lobe(bands) / math.pi)[band_of(bands)][:, None]
    rows = []
    if radiance is None:             # as the irradiance rows imply, for the basis detection
        factor = irradiance_coefficients(np.ones_like(irradiance), window)
        radiance = np.divide(irradiance, factor, out=np.zeros_like(irradiance), where=factor != 0)
        pairs = []
    else:
        pairs = [("radiance", lobe * radiance, lobe * expected)]
    pairs.append(("irradiance", irradiance, irradiance_coefficients(expected, window)))
    for label, file_rows, ref_rows in pairs:
        errors = relative_errors(basis @ file_rows, basis @ ref_rows, ref.weights)
        rows.append(LevelFigure(f.name, "sh", None, bands, label, *summarise(errors), basis.shape[0]))
    return rows, lambda: detection.sh_conventions(f.name, radiance, irradiance, expected, window,
                                                  basis, lobe, ref.weights)


def lut_figures(f, table, single):
    reference = multiscatter_layout(single) if f.multiscatter else single
    errors = np.abs(table[..., :2].astype(np.float64) - reference).reshape(-1)
    return [LevelFigure(f.name, "lut", None, table.shape[0],
                        "bias, scale+bias" if f.multiscatter else "scale, bias",
                        *summarise(errors), table.shape[0] * table.shape[1], "absolute")]


def _panorama_texels(h, w, count, seed):
    """Flat indices of `count` texels of an h x w panorama (all when count >= h w), sorted."""
    if count >= h * w:
        return np.arange(h * w)
    return np.sort(np.random.default_rng(seed).choice(h * w, count, replace=False))


def panorama_figures(f, ref, samples):
    """Rows for PlayCanvas's envAtlas (every rect inside its seam, and the seams) or skybox:
    each texel of a panorama (u, v) holds PlayCanvas direction PANORAMA_FRAME e(u, v), in the
    target's frame. Level 0 and its mips against the source's area average over the texel's
    (u, v) footprint (8 x 8 sub-samples), GGX level l against P at alpha = (2l/11)^2 (1 at
    l = 6), the ambient rect against exact E/pi; each reference through the file's own 8-bit
    RGBP (and its clamp at 64), so the rows measure the baker, not the format."""
    pa = playcanvas_atlas
    turn = np.asarray(pa.PANORAMA_FRAME, float)
    env = ref.env
    panorama = Source(env.kind, env.pixels, env.lattice, turn.T @ env.frame)
    if f.form == "playcanvas_skybox":
        parts = [(0, "0", pa.read_rgbp_png(f.path), None)]
    else:
        atlas = pa.read_atlas(f.path)
        parts = ([(0, "0" + (f", mip {m}" if m else ""), p, None)
                  for m, p in enumerate(atlas["shiny"])]
                 + [(l, f"{pa.ggx_roughness(l):.3g}", atlas["ggx"][l], pa.ggx_roughness(l))
                    for l in pa.GGX_LEVELS] + [(None, "E/pi (ambient)", atlas["ambient"], "E")])
    rows = []
    for seed, (level, label, values, what) in enumerate(parts):
        # a latlong source in this frame at the panorama's size is its own level 0 (each texel
        # the source texel's average over itself); wide panoramas are compared reduced
        same = (env.kind == "latlong" and env.pixels.shape[:2] == values.shape[:2]
                and np.array_equal(panorama.frame, np.eye(3)))
        own = np.ascontiguousarray(env.pixels, np.float32) if same else None
        while values.shape[1] > reference.PANORAMA_WIDTH and not values.shape[0] % 2:
            values = downsample_latlong(np.ascontiguousarray(values, np.float32))
            own = None if own is None else downsample_latlong(own)
            label = f"{label} (at {values.shape[1]} wide)"
        h, w = values.shape[:2]
        index = _panorama_texels(h, w, samples, seed)
        if what is None:
            expected = (own if own is not None else reference.panorama_level0(panorama, w, h)).reshape(-1, 3)[index]
        else:
            dirs = latlong_directions(w, h).reshape(-1, 3)[index] @ turn.T
            expected = ref.irradiance(dirs) if what == "E" else ref.specular(dirs, what * what)
        expected = pa.rgbp_decode(pa.rgbp_encode(expected, warn=False))
        rows.append(LevelFigure(f.name, "specular" if what != "E" else "irradiance", level, w, label,
                                *summarise(relative_errors(values.reshape(-1, 3)[index].astype(np.float64),
                                                           expected.astype(np.float64), ref.weights)),
                                len(index)))
    if f.form == "playcanvas_atlas":
        rects = [*pa.SHINY, *pa.GGX.values(), pa.AMBIENT]
        border = lambda a: np.concatenate([a[0], a[-1], a[1:-1, 0], a[1:-1, -1]])
        got = np.concatenate([border(pa.rect_pixels(atlas["atlas"], r)) for r in rects])
        want = np.concatenate([border(pa.with_seam(pa.rect_pixels(atlas["atlas"], r)[1:-1, 1:-1]))
                               for r in rects])
        rows.append(LevelFigure(f.name, "seams", None, pa.SIZE, "seams continue the rects",
                                *summarise(relative_errors(got.astype(np.float64),
                                                           want.astype(np.float64), ref.weights)),
                                len(got)))
    return rows, lambda: _panorama_conventions(f, parts[0][2], ref, samples)


def _panorama_conventions(f, level0, ref, samples):
    """Findings for a panorama file: its level 0 as a cube, through cube_conventions, against
    a reference clamped as RGBP clamps (a sun's 64 would otherwise read as a scale)."""
    import copy
    turn = np.asarray(playcanvas_atlas.PANORAMA_FRAME, float)
    cube = to_cube(Source("latlong", np.ascontiguousarray(level0, np.float32), "gl", turn), 64)
    clamped = copy.copy(ref)
    clamped.level0_cube = lambda n, lattice: np.minimum(ref.level0_cube(n, lattice),
                                                        playcanvas_atlas.RGBP_MAX)
    as_cube = BakeFile(f.path, f.name, "specular", frame=f.frame)
    return detection.cube_conventions(as_cube, [cube], "gl", clamped, samples)


# --------------------------------------------------------------------------- the check

def _load_in_frame(source, frame, working_size, load_options):
    """The source, turned into a target bake's engine frame (None: envbake's own), read for
    cube faces up to working_size (load_environment)."""
    env = load_environment(source, working_size=working_size, **load_options)
    if frame is not None:
        env.frame = frame @ env.frame
    return env


def baked_options(bake):
    """The BakeOptions (pipeline/options.py) a bake folder's manifest records, or None: a single
    file, or a manifest written before envbake recorded them."""
    from ..pipeline.options import BakeOptions
    path = os.path.join(os.fspath(bake), "manifest.json")
    if not os.path.isfile(path):
        return None
    try:
        with open(path, "rb") as f:
            record = json.loads(f.read().decode("utf-8")).get("options")
        return BakeOptions.from_record(record) if isinstance(record, dict) else None
    except (OSError, ValueError, TypeError, AttributeError):
        return None             # _manifest_files reports a broken manifest


# how the source is read, when check's caller leaves an option at its default
_READ_DEFAULTS = {"sanitize": False, "input_space": None, "working_space": None, "rotate": 0.0,
                  "up": "y", "mirror": None, "input_transfer": None}


def _read_as_baked(load_options, recorded):
    """load_options, with those left at their defaults taken from the bake's own options (a
    bake made with --mirror z is read with --mirror z unless told otherwise)."""
    merged = dict(load_options)
    for name, value in recorded.environment().items():
        if merged.get(name, _READ_DEFAULTS[name]) == _READ_DEFAULTS[name]:
            merged[name] = value
    return {k: v for k, v in merged.items() if k in load_options or v != _READ_DEFAULTS[k]}


def check(bake, source, kind=None, samples=DEFAULT_SAMPLES, tolerance=DEFAULT_TOLERANCE,
          detect=False, **load_options):
    """Check a bake folder or file against the definitions evaluated on `source` (any input
    envbake reads; load_options as load_environment's: rotate, up, mirror, sanitize,
    input_space, working_space, input_transfer). A bake folder's manifest records the options it
    was baked with (BakeOptions): those of reading the source that the caller leaves at their
    defaults are taken from it. Returns a CheckResult; conventions are detected for every
    file that fails, or for all with detect=True."""
    if not 1 <= samples <= 1 << 20:
        raise UsageError(f"--samples {samples} is out of range 1..1048576")
    if not tolerance > 0:
        raise UsageError(f"--tolerance {tolerance} must be a positive percentage")
    source = os.fspath(source)
    files = bake_files(bake, source, kind)
    result = CheckResult(os.fspath(bake), source, float(tolerance), int(samples))
    recorded = baked_options(bake) if os.path.isdir(os.fspath(bake)) else None
    if recorded is not None:
        load_options = _read_as_baked(load_options, recorded)
        result.baked_with = recorded.command_line()
    ref = None
    cubes = {id(f): read_cube_file(f) for f in files
             if f.kind in ("specular", "irradiance") and f.form not in PANORAMAS}
    working_size = max([largest_face()] + [levels[0].shape[1] for levels, _ in cubes.values()])
    for f in files:
        if f.kind == "lut":
            table = read_lut(f.path)
            single = brdf_lut(size=table.shape[0], samples=LUT_REFERENCE_SAMPLES).astype(np.float64)
            rows = lut_figures(f, table, single)
            conventions = lambda: detection.lut_conventions(f.name, table, single)
        else:
            ref = ref or Reference(_load_in_frame(source, f.frame, working_size, load_options))
            if f.form in PANORAMAS:
                rows, conventions = panorama_figures(f, ref, samples)
            elif f.kind == "sh":
                rows, conventions = sh_figures(f, ref)
            else:
                levels, lattice = cubes[id(f)]
                figures = specular_figures if f.kind == "specular" else irradiance_figures
                rows = figures(f, levels, lattice, ref, samples)
                conventions = lambda: detection.cube_conventions(f, levels, lattice, ref, samples)
        for row in rows:
            row.tolerance = (min(tolerance, f.level0_tolerance)
                             if row.kind == "specular" and row.level == 0 else float(tolerance))
            row.passed = bool(row.mean <= row.tolerance)
        result.figures.extend(rows)
        if detect or not all(row.passed for row in rows):
            result.findings.extend(conventions())
    result.passed = all(row.passed for row in result.figures)
    return result
