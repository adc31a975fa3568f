"""Conventions detection for `check`: which conventions would make a bake agree with its
source, named as the envbake options that reproduce them.

- Orientation: of the 48 cube symmetries S (sphere/symmetry.py), the one for which the file's
  level 0 (or irradiance map), at 32 x 32 per face, best matches the reference read through S,
  each S with its best luminance scale k = sum(Y_file Y_ref) / sum(Y_ref^2). A file that holds
  at d what envbake holds at S d is envbake's bake with the frame F = S^T (times the frame
  options given to check), which names --rotate/--up/--mirror when they reach it. Then each
  face on its own: the best of the 8 transforms of a square (one face flipped or turned).
- Scale: k near pi is E stored instead of E/pi; other k are reported as they are.
- Roughness per level (specular, levels >= 1): the mapping of lighting/roughness.py whose
  definition fits the file best, under the orientation and scale found.
- SH: E versus E/pi on the irradiance rows; the Condon-Shortley phase (odd m negated).
- LUT: the 8 transforms of the image x R/G order x single- or multiscatter form.
"""
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..lighting.lut import multiscatter_layout
from ..lighting.harmonics import auto_window, irradiance_coefficients, project
from ..lighting.roughness import MAPPINGS, level_roughness
from ..lighting.specular import phong_exponents
from ..sphere import frames
from ..sphere.geometry import FACE_NAMES, cube_directions, texel_directions
from ..sphere.resample import Source, to_cube
from ..sphere.symmetry import FACE_TRANSFORMS, cube_symmetries, describe, read_through
from .measure import best_scale, colour_error, mean_error, sample_texels

DETECT_SIZE = 32
SCALE_TOLERANCE = 0.05       # a scale within 5% of 1 (or of pi) is no finding
FACE_MARGIN = 0.5            # a face transform must halve the face's error to be named


@dataclass
class Finding:
    """One convention found: `what` it concerns, a description, the envbake options that
    reproduce it ('' when envbake's own, None when no option does), and the mean error in
    percent under it."""
    file: str
    what: str
    description: str
    options: Optional[str]
    error: float
    envbake: bool            # whether this is envbake's own convention


def _gl_cube(faces, lattice, size):
    if lattice == "gl" and faces.shape[1] == size:
        return faces.astype(np.float64)
    return to_cube(Source("cube", np.ascontiguousarray(faces, np.float32), lattice), size).astype(np.float64)


# --------------------------------------------------------------------------- cube maps

def orientation(file_cube, ref_cube, weights):
    """(S, k, error, (error, S, k) of the runner-up) of the best symmetry for two 'gl' cubes of
    one size, on colour_error after the best scale."""
    flat_file = file_cube.reshape(-1, 3)
    rows = []
    for s in cube_symmetries():
        ref = read_through(ref_cube, s).reshape(-1, 3)
        k = best_scale(flat_file, ref, weights)
        rows.append((colour_error(flat_file, k * ref), s, k))
    rows.sort(key=lambda row: row[0])
    return rows[0][1], rows[0][2], rows[0][0], rows[1]


def face_transforms(file_cube, ref_cube, k):
    """[(face, transform name, error, error as is)] for faces that one transform fixes."""
    out = []
    for face in range(6):
        f = file_cube[face].reshape(-1, 3)
        errors = {name: colour_error(f, k * t(ref_cube[face]).reshape(-1, 3))
                  for name, t in FACE_TRANSFORMS.items()}
        best = min(errors, key=errors.get)
        if best != "as is" and errors[best] < FACE_MARGIN * errors["as is"]:
            out.append((face, best, errors[best], errors["as is"]))
    return out


def _frame_words(s, given):
    """The options reproducing a file that holds at d what envbake holds at S d, when the
    source was read with frame `given`."""
    options = frames.options_for(s.T @ given)
    return None if options is None else frames.command_line(*options)


def _scale_finding(name, kind, k, error):
    if abs(k / np.pi - 1.0) < SCALE_TOLERANCE:
        return Finding(name, "scale", f"stores E, pi times E/pi (scale {k:.4g})", None, error, False)
    if abs(k - 1.0) >= SCALE_TOLERANCE:
        return Finding(name, "scale", f"values scaled by {k:.4g}", None, error, False)
    return None


def cube_conventions(f, levels, lattice, ref, samples):
    """Findings for a specular or irradiance cube file (see the module docstring)."""
    weights = ref.weights
    n0 = levels[0].shape[1]
    size = min(DETECT_SIZE, n0)
    file_cube = _gl_cube(levels[0], lattice, size)
    if f.kind == "specular":
        ref_cube = _gl_cube(ref.level0_cube(n0, lattice), lattice, size)
    else:
        ref_cube = ref.irradiance(cube_directions(size).reshape(-1, 3), f.sh).reshape(6, size, size, 3)
    s, k, error, runner_up = orientation(file_cube, ref_cube, weights)
    identity = np.array_equal(s, np.eye(3))
    words = _frame_words(s, ref.env.frame)
    tie = (f" (or {describe(runner_up[1])}, which fits as well: the source has that symmetry)"
           if runner_up[0] < 1.1 * error + 0.01 else "")
    findings = [Finding(f.name, "orientation",
                        ("faces as envbake's" if identity else describe(s)) + tie,
                        words if words is not None else None, error, identity)]
    oriented = read_through(ref_cube, s)
    for face, name, face_error, before in face_transforms(file_cube, oriented, k):
        findings.append(Finding(f.name, "face", f"face {FACE_NAMES[face]} {name} (its error "
                                f"{before:.1f}% as is)", None, face_error, False))
    scale = _scale_finding(f.name, f.kind, k, error)
    if scale:
        findings.append(scale)
    if f.kind == "specular" and len(levels) > 1:
        findings.append(roughness_mapping(f, levels, lattice, ref, samples, s, k))
    if f.kind == "irradiance":
        findings.append(irradiance_model(f, file_cube, s, k, ref))
    return findings


SH_MODELS = [(bands, window) for bands in (2, 3, 4) for window in ("none", "auto")]


def irradiance_model(f, file_cube, s, k, ref):
    """Whether the map is exact E/pi or E/pi of a few SH bands (with or without envbake's
    auto window), whichever fits `file_cube` ('gl') best under symmetry s and scale k."""
    size = file_cube.shape[1]
    dirs = cube_directions(size).reshape(-1, 3) @ s.T
    values = file_cube.reshape(-1, 3)
    scores = {None: mean_error(values, k * ref.irradiance(dirs), ref.weights)}
    for bands, window in SH_MODELS:
        radiance = project(ref.env, bands)
        w = auto_window(radiance) if window == "auto" else {"kind": "none"}
        scores[bands, window] = mean_error(values, k * ref.irradiance(dirs, (bands, w)), ref.weights)
    best = min(scores, key=scores.get)
    declared = None if f.sh is None else (f.sh[0], "auto" if f.sh[1].get("kind") != "none" else "none")
    if best is None:
        words, options = "exact E/pi (a direct cosine convolution)", "--method exact"
    else:
        words = f"E/pi of {best[0]}-band SH" + (", envbake's auto window" if best[1] == "auto" else ", no window")
        options = f"--method sh --bands {best[0]}" + (" --window none" if best[1] == "none" else "")
    return Finding(f.name, "irradiance", f"{words} (exact E/pi: {scores[None]:.2f}% error)",
                   options, scores[best], best == declared)


def roughness_mapping(f, levels, lattice, ref, samples, s, k):
    """The roughness mapping that fits levels >= 1 best, under symmetry s and scale k."""
    weights = ref.weights
    count = max(64, samples // 2)
    texels = []
    for level, faces in enumerate(levels[1:], start=1):
        n = faces.shape[1]
        index = sample_texels(n, count, level)
        texels.append((level, faces.reshape(-1, 3)[index].astype(np.float64),
                       texel_directions(index, n, lattice) @ s.T))
    scores = {}
    exponents = phong_exponents(len(levels))
    for mapping in (*MAPPINGS, "phong"):
        errors = []
        for level, values, dirs in texels:
            if mapping == "phong":          # Phong's own lobes, not a GGX match of them
                expected = ref.specular(dirs, 0.0, exponents[level])
            else:
                r = level_roughness(mapping, level, len(levels))
                expected = ref.specular(dirs, r * r)
            errors.append(mean_error(values, k * expected, weights))
        scores[mapping] = (float(np.mean(errors)), float(np.max(errors)))
    best = min(scores, key=lambda m: scores[m][0])
    mean, worst = scores[best]
    words = PHONG_WORDS if best == "phong" else f"roughness per level: {MAPPINGS[best]}"
    options = "" if best == "envbake" else ("--lobe phong" if best == "phong" else None)
    return Finding(f.name, "roughness", f"{words}; levels 1+ mean error {mean:.2f}%, worst "
                   f"level {worst:.2f}% (envbake's mapping: {scores['envbake'][0]:.2f}%)",
                   options, mean, best == "envbake")


PHONG_WORDS = ("Phong lobes, level i the normalised (r.l)^n with cmft's phongbrdf exponents "
               "n = 2^(10 (1 - i/(L-1)) + 1)")


# --------------------------------------------------------------------------- SH

def sh_conventions(name, radiance, irradiance, expected, window, basis, lobe, weights):
    """Findings for SH rows against the projection `expected`, evaluated through `basis`
    (directions x coefficients) with the clamped-cosine lobe (A_l/pi per coefficient)."""
    findings = []
    ref_e = basis @ irradiance_coefficients(expected, window)
    file_e = basis @ irradiance
    k = best_scale(file_e, ref_e, weights)
    scale = _scale_finding(name, "irradiance", k, mean_error(file_e, k * ref_e, weights))
    if scale:
        scale.description = "irradiance rows: " + scale.description
        findings.append(scale)
    bands = int(round(np.sqrt(radiance.shape[0])))
    m = np.concatenate([np.arange(-l, l + 1) for l in range(bands)])
    phase = np.where(m % 2 == 1, -1.0, 1.0)[:, None]
    plain = mean_error(basis @ (lobe * radiance), basis @ (lobe * expected), weights)
    flipped = mean_error(basis @ (lobe * phase * radiance), basis @ (lobe * expected), weights)
    if flipped < FACE_MARGIN * plain:
        findings.append(Finding(name, "sh basis", "radiance rows carry the Condon-Shortley "
                                "phase (odd m negated)", None, flipped, False))
    else:
        findings.append(Finding(name, "sh basis", "radiance rows in envbake's basis", "",
                                plain, True))
    return findings


# --------------------------------------------------------------------------- LUT

LUT_WORDS = {
    "as is": "axes as envbake's (NoV along the columns, roughness down the rows, row 0 smooth)",
    "flipped left-right": "NoV reversed along the columns",
    "flipped upside down": "roughness rows reversed (row 0 the roughest: a bottom-left origin)",
    "turned 180 degrees": "both axes reversed",
    "transposed": "axes swapped (NoV down the rows, roughness along the columns)",
    "turned 90 degrees clockwise": "axes swapped, roughness reversed",
    "turned 90 degrees counter-clockwise": "axes swapped, NoV reversed",
    "anti-transposed": "axes swapped and both reversed",
}


def lut_conventions(name, table, reference_single):
    """The transform, channel order and form under which the file matches best."""
    single = reference_single
    forms = {"single-scatter (R = scale, G = bias)": (single, ""),
             "multiscatter (R = bias, G = scale + bias)": (multiscatter_layout(single), "--multiscatter")}
    data = table[..., :2].astype(np.float64)
    best = None
    for form, (ref, option) in forms.items():
        for order, channels in (("R, G", [0, 1]), ("G, R", [1, 0])):
            for transform, t in FACE_TRANSFORMS.items():
                error = float(np.mean(np.abs(data - t(ref[..., channels]))) * 100.0)
                if best is None or error < best[0]:
                    best = (error, form, option, order, transform)
    error, form, option, order, transform = best
    plain = transform == "as is" and order == "R, G"
    words = f"{form}, {LUT_WORDS[transform]}" + ("" if order == "R, G" else ", R and G swapped")
    return [Finding(name, "lut", words, option if plain else None, error,
                    plain and not option)]
