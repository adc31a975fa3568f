"""`preview`: a CPU rendering of spheres lit by a bake, shaded as a real-time engine would.

Rows: a white dielectric (F0 = 0.04, albedo 1) and gold (F0 = (1.00, 0.78, 0.34), no diffuse);
columns: perceptual roughness 0 .. 1. Orthographic spheres seen from +Z (v = (0, 0, 1)):

    +--------------------------------------------------------------------------+
    |  colour = albedo * E/pi(n)  +  prefiltered(R, lod = roughness (L-1))     |
    |                                * (F0 * LUT.scale + LUT.bias)             |
    +--------------------------------------------------------------------------+

(with --specular-method dominant or multitap, the prefiltered term is that method's lookup:
lighting/specular_lookup.py)

with E/pi from the SH coefficients, the prefiltered cube sampled trilinearly between levels and
the LUT bilinearly at (NoV, roughness), as a shader does. Behind the spheres, the environment
(level 0) through a pinhole camera looking down -Z. Below them, a strip with every prefiltered
level as a latlong, and a caption. Tone mapping: ACES filmic (Narkowicz 2015 fit), then sRGB.
"""
import json
import math
import os
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..config import NJIT_PARALLEL
from ..errors import InputError
from ..lighting.harmonics import normalisation, sh_eval
from ..lighting.multitap import table_for
from ..lighting.specular_lookup import METHODS, NO_TABLE, lut_lookup, prefiltered
from ..pipeline.conventions import CONVENTIONS
from ..pipeline.inputs import read_cube_levels, read_table
from ..sphere import frames
from ..sphere.resample import Source, pad_pyramid, sample_cube_trilinear, to_cube, to_latlong

GOLD_F0 = (1.0, 0.782, 0.344)
DIELECTRIC_F0 = (0.04, 0.04, 0.04)
TONEMAP = "ACES filmic (Narkowicz 2015)"
FOV_DEGREES = 60.0


@dataclass
class BakeData:
    """What the renderer needs: specular levels [(6, n, n, 3)], irradiance SH (E/pi) rows
    (bands^2, 3), the LUT (N, N, >= 2) with R = scale, G = bias, and words for the caption."""
    specular: list
    irradiance_sh: np.ndarray
    lut: np.ndarray
    source: str
    settings: str = ""
    exponents: list = None       # a Phong chain's exponent per level (--lobe phong)
    conventions: dict = None     # manifest.json's `conventions`
    ltc_files: tuple = None      # the bake's LTC tables (ltc_1, ltc_2), when it has them


# A Phong chain is shaded as Phong-prefiltered maps are: F0 times the level, no split-sum
# LUT (scale 1, bias 0 everywhere).
PHONG_LUT = np.tile(np.array([1.0, 0.0], np.float32), (2, 2, 1))


# --------------------------------------------------------------------------- inputs

def _manifest_part(manifest_path, manifest):
    """(specular file, LUT file, irradiance SH rows, source, settings) of a manifest, checked
    so that nothing it says can make the renderer index past an array."""
    outputs = {o["kind"]: o for o in manifest["outputs"]}
    spec, lut_out, sh_out = outputs["specular"], outputs["brdf_lut"], outputs["sh"]
    if lut_out.get("multiscatter"):
        raise InputError(f"{manifest_path}: the preview shades with the single-scattering LUT; "
                         "bake without --multiscatter")
    irr_sh = np.asarray(sh_out["coefficients"][0]["irradiance"], np.float64)
    bands = int(round(math.sqrt(irr_sh.shape[0]))) if irr_sh.ndim == 2 else 0
    if not (irr_sh.ndim == 2 and irr_sh.shape == (bands * bands, 3) and 1 <= bands <= 8
            and np.isfinite(irr_sh).all()):
        raise ValueError("the SH irradiance rows are not bands^2 finite [r, g, b] rows")
    window = sh_out["window"]
    window = window[0] if isinstance(window, list) else window
    strength = window.get("strength")
    settings = (f"specular {int(spec['face_size'])}^2 x {len(spec['levels'])} levels, "
                f"{spec.get('samples')} samples; SH {bands} bands, window {window.get('kind')}"
                + (f" {float(strength):.3g}" if strength is not None else "")
                + f"; LUT {int(lut_out['size'])}^2")
    exponents = None
    if spec.get("lobe", "ggx") == "phong":
        exponents = [float(level["exponent"]) for level in spec["levels"]]
        settings = "Phong " + settings
    ltc = outputs.get("ltc")
    ltc_files = tuple(str(f) for f in ltc["file"]) if ltc else None
    if ltc_files is not None and len(ltc_files) != 2:
        raise ValueError("the LTC output does not name two tables")
    return (str(spec["file"]), str(lut_out["file"]), irr_sh, str(manifest["sources"][0]["path"]),
            settings, exponents, ltc_files)


def load_bake(path):
    """BakeData from a bake directory or its manifest.json."""
    path = os.fspath(path)
    manifest_path = os.path.join(path, "manifest.json") if os.path.isdir(path) else path
    folder = os.path.dirname(manifest_path)
    try:
        with open(manifest_path, "rb") as f:
            manifest = json.loads(f.read().decode("utf-8"))
        if isinstance(manifest, dict) and isinstance(manifest.get("target"), dict):
            raise InputError(f"{manifest_path}: a --target {manifest['target'].get('name')} bake "
                             "holds the engine's files, in its frame and roughness mapping, and no "
                             "BRDF LUT; preview or view an envbake bake of the same input "
                             "(`envbake bake IN -o DIR`), or `envbake check` this one")
        (spec_file, lut_file, irr_sh, source, settings, exponents,
         ltc_files) = _manifest_part(manifest_path, manifest)
        conventions = dict(manifest.get("conventions") or {})
    except FileNotFoundError:
        raise InputError(f"{manifest_path}: no such file; give a bake directory, its "
                         "manifest.json, or an environment map") from None
    except IsADirectoryError:
        raise InputError(f"{manifest_path}: is a directory, not a manifest") from None
    except (ValueError, KeyError, TypeError, IndexError, AttributeError, OverflowError) as exc:
        raise InputError(f"{manifest_path}: not an envbake manifest ({type(exc).__name__}: "
                         f"{str(exc)[:80]}); bake one with `envbake bake IN -o DIR`") from None
    levels, lattice = read_cube_levels(os.path.join(folder, spec_file))
    specular = [lv if lattice == "gl" else to_cube(Source("cube", lv, lattice), lv.shape[1])
                for lv in levels]
    lut = read_table(os.path.join(folder, lut_file))
    if lut.ndim != 3 or lut.shape[2] < 2:
        raise InputError(f"{os.path.join(folder, lut_file)}: a BRDF LUT needs two channels "
                         "(scale, bias)")
    if exponents is not None:
        if len(exponents) != len(specular):
            raise InputError(f"{manifest_path}: {len(exponents)} Phong exponents for "
                             f"{len(specular)} levels")
        lut = PHONG_LUT
    return BakeData(specular=specular, irradiance_sh=irr_sh, lut=lut, source=source,
                    settings=settings, exponents=exponents, conventions=conventions,
                    ltc_files=ltc_files and tuple(os.path.join(folder, f) for f in ltc_files))


def bake_in_memory(env, lobe="ggx"):
    """BakeData of an environment with the default settings (GGX, or lobe='phong' with
    cmft's exponents), without writing files."""
    from ..pipeline.jobs import brdf_lut, prefilter, sh
    from ..lighting.specular import DEFAULT_SAMPLES, phong_exponents
    c = sh(env)
    chain = prefilter(env, lobe=lobe)
    lut = brdf_lut() if lobe == "ggx" else PHONG_LUT
    w = c.window
    settings = (f"{'Phong ' if lobe == 'phong' else ''}specular {chain[0].shape[1]}^2 x "
                f"{len(chain)} levels, {DEFAULT_SAMPLES} samples; "
                f"SH {c.bands} bands, window {w['kind']}"
                + (f" {w['strength']:.3g}" if "strength" in w else "")
                + (f"; LUT {lut.shape[0]}^2" if lobe == "ggx" else ""))
    return BakeData(specular=chain, irradiance_sh=c.irradiance, lut=lut, source=env.source,
                    settings=settings,
                    exponents=phong_exponents(len(chain)) if lobe == "phong" else None,
                    conventions=dict(CONVENTIONS, frame=_frame_of(env)))


def _frame_of(env):
    """The frame record of manifest.json for an environment turned by the frame options."""
    options = frames.options_for(env.frame)
    if options is not None:
        return frames.describe(*options)
    return {"matrix": np.asarray(env.frame).round(12).tolist(),
            "meaning": "world direction = matrix @ file direction"}


# --------------------------------------------------------------------------- rendering

@njit(**NJIT_PARALLEL)
def _render(width, height, cols, rows, roughness, f0, albedo, pyr, offsets, sizes, sh_rows,
            bands, K, lut, supersample, tan_half_fov, method, table):
    out = np.zeros((height, width, 3), np.float32)
    cell = width // cols
    radius = 0.42 * cell
    levels = sizes.shape[0]
    for y in prange(height):
        basis = np.empty(bands * bands)
        taps = np.empty((table.shape[2], 3))
        for x in range(width):
            acc0 = 0.0
            acc1 = 0.0
            acc2 = 0.0
            for sy in range(supersample):
                for sx in range(supersample):
                    px = x + (sx + 0.5) / supersample
                    py = y + (sy + 0.5) / supersample
                    col = min(int(px // cell), cols - 1)
                    row = min(int(py // cell), rows - 1)
                    lx = (px - (col + 0.5) * cell) / radius
                    ly = -(py - (row + 0.5) * cell) / radius
                    d2 = lx * lx + ly * ly
                    if d2 <= 1.0:
                        nx, ny, nz = lx, ly, math.sqrt(1.0 - d2)
                        NoV = max(nz, 1e-4)
                        r = roughness[col]
                        # the chain at R = reflect(-v, n), v = (0, 0, 1), or the method's taps
                        s0, s1, s2 = prefiltered(pyr, offsets, sizes, table, method, nx, ny, nz,
                                                 0.0, 0.0, 1.0, r, taps)
                        scale, bias = lut_lookup(lut, NoV, r)
                        sh_eval(bands, K, nx, ny, nz, basis)
                        e0 = 0.0
                        e1 = 0.0
                        e2 = 0.0
                        for k in range(bands * bands):
                            e0 += sh_rows[k, 0] * basis[k]
                            e1 += sh_rows[k, 1] * basis[k]
                            e2 += sh_rows[k, 2] * basis[k]
                        acc0 += albedo[row, 0] * max(e0, 0.0) + s0 * (f0[row, 0] * scale + bias)
                        acc1 += albedo[row, 1] * max(e1, 0.0) + s1 * (f0[row, 1] * scale + bias)
                        acc2 += albedo[row, 2] * max(e2, 0.0) + s2 * (f0[row, 2] * scale + bias)
                    else:
                        # the environment through a pinhole camera looking down -Z
                        dx = (2.0 * px / width - 1.0) * tan_half_fov
                        dy = -(2.0 * py / width - height / width) * tan_half_fov
                        inv = 1.0 / math.sqrt(dx * dx + dy * dy + 1.0)
                        b0, b1, b2 = sample_cube_trilinear(pyr, offsets, sizes, 0.0,
                                                           dx * inv, dy * inv, -inv)
                        acc0 += b0
                        acc1 += b1
                        acc2 += b2
            n = supersample * supersample
            out[y, x, 0] = acc0 / n
            out[y, x, 1] = acc1 / n
            out[y, x, 2] = acc2 / n
    return out


def sphere_layout(width, cols=6, rows=2):
    """Cell size, radius and the centres (x, y) of sphere (row, col) in pixels."""
    cell = width // cols
    return {"cell": cell, "radius": 0.42 * cell, "cols": cols, "rows": rows,
            "centre": lambda row, col: ((col + 0.5) * cell, (row + 0.5) * cell),
            "roughness": np.linspace(0.0, 1.0, cols)}


def render_spheres(data, width=1024, cols=6, supersample=2, method="split-sum", taps=4):
    """Linear HDR image (2 * width/cols, width, 3) of the sphere grid, and its layout; the
    specular lookup by `method` (lighting/specular_lookup.py; multitap with `taps` taps)."""
    lay = sphere_layout(width, cols)
    height = 2 * lay["cell"]
    pyr, offsets, sizes = pad_pyramid([np.ascontiguousarray(lv, np.float32) for lv in data.specular])
    bands = int(round(math.sqrt(data.irradiance_sh.shape[0])))
    f0 = np.array([DIELECTRIC_F0, GOLD_F0], np.float64)
    albedo = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]])
    img = _render(width, height, cols, 2, lay["roughness"], f0, albedo, pyr, offsets, sizes,
                  np.ascontiguousarray(data.irradiance_sh, np.float64), bands,
                  normalisation(bands), np.ascontiguousarray(data.lut, np.float32), supersample,
                  math.tan(math.radians(FOV_DEGREES) / 2), METHODS.index(method),
                  table_for(len(data.specular), taps, "ggx" if data.exponents is None else "phong",
                            "--specular-method multitap") if method == "multitap" else NO_TABLE)
    return img, lay


def level_strip(data, width):
    """Every prefiltered level as a latlong thumbnail, side by side: (h, width, 3)."""
    count = len(data.specular)
    thumb = max(2, (width // count) // 2 * 2)
    tiles = [to_latlong(Source("cube", np.ascontiguousarray(lv, np.float32)), thumb) for lv in data.specular]
    strip = np.zeros((thumb // 2, width, 3), np.float32)
    for i, t in enumerate(tiles):
        strip[:, i * thumb:(i + 1) * thumb] = t
    return strip


def tonemap(linear, exposure=0.0):
    """ACES filmic (Narkowicz 2015 fit) of linear * 2^EV, then the sRGB transfer function."""
    x = np.maximum(linear * (2.0 ** exposure), 0)
    y = np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0, 1)
    return np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1 / 2.4) - 0.055).astype(np.float32)


def caption(width, lines):
    """A dark band with lines of text (OpenImageIO's bundled font)."""
    import OpenImageIO as oiio
    import textwrap
    size = max(10, min(18, width // 60))
    per_line = max(20, int(width / (0.55 * size)))
    lines = [part for text in lines for part in textwrap.wrap(text, per_line)]
    height = len(lines) * (size + 6) + size // 2 + 6
    buf = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, "float"))
    oiio.ImageBufAlgo.fill(buf, (0.08, 0.08, 0.08))
    for i, text in enumerate(lines):
        oiio.ImageBufAlgo.render_text(buf, 8, (i + 1) * (size + 6), text, size, "",
                                      (0.9, 0.9, 0.9))
    return np.asarray(buf.get_pixels(oiio.FLOAT), np.float32).reshape(height, width, 3)


def preview_image(data, width=1024, exposure=0.0, method="split-sum", taps=4):
    """The whole picture, tone mapped and sRGB-encoded, (H, width, 3) in [0, 1]."""
    spheres, _ = render_spheres(data, width, method=method, taps=taps)
    strip = level_strip(data, width)
    columns = ("columns roughness 0 .. 1" if data.exponents is None else
               "columns the Phong levels, n = " + ", ".join(f"{n:g}" for n in data.exponents)
               + " (specular F0 x the level)")
    lines = [f"envbake preview of {os.path.basename(data.source)}: rows dielectric (F0 0.04, white) "
             f"and gold; {columns}",
             f"{data.settings}; specular lookup {method}"
             + (f" (K = {taps})" if method == "multitap" else "")
             + f"; tone mapping {TONEMAP}, exposure {exposure:+g} EV; strip: every prefiltered level"]
    body = tonemap(np.concatenate([spheres, strip]), exposure)
    return np.concatenate([body, caption(width, lines)])
