"""`bake --target gltf`: a glTF carrying the bake as an EXT_lights_image_based light, written
into a copy of the user's model (--into) or into a minimal scene, with what the extension's
one implementation reads (Babylon.js's glTF loader, 9.28:
loaders/src/glTF/2.0/Extensions/EXT_lights_image_based.pure.ts, which hands the faces to
RawCubeTexture.updateRGBDAsync -> EnvironmentTextureTools._UpdateRGBDAsync), or with
--gltf-convention spec what the extension's text says.

    +---------------------+------------------------------------+------------------------------+
    |                     | babylon (default)                  | spec (the text, literally)   |
    +---------------------+------------------------------------+------------------------------+
    | world               | Babylon's scene, left-handed:      | glTF's, right-handed, +Y up  |
    |                     | engine = (x, y, -z) of envbake's   | = envbake's                  |
    | faces               | +X -X +Y -Y +Z -Z, OpenGL table, each PNG's last row at t = 0    |
    | a face's PNG holds  | RGBD(L^(1/2.2)), Babylon's RGBD    | rgb / D = L (linear RGBD)    |
    |                     | (rgb bytes with 1/2.2): the loader |                              |
    |                     | leaves the texture in gamma space  |                              |
    | level l of L holds  | alpha = N^(l/(L-1) - 1), level 0   | r = l/(L-1), alpha = r^2     |
    |                     | unfiltered (lodGenerationScale =   |                              |
    |                     | (L-1)/log2 N, lod = s log2(N a))   |                              |
    | irradiance-         | A_l L_lm (irradiance SH) in        | A_l L_lm in envbake's basis  |
    | Coefficients        | Babylon's basis (Condon-Shortley   | (SPEC.md; Ramamoorthi &      |
    |                     | signs on l1-1, l11, l2-1, l21):    | Hanrahan's, no phase)        |
    |                     | the loader scales by intensity,    |                              |
    |                     | then 1/pi                          |                              |
    | intensity, rotation | 1 (written: the loader multiplies the SH by it, and undefined   |
    |                     | gives NaN, black spheres), rotation [0, 0, 0, 1]                 |
    +---------------------+------------------------------------+------------------------------+

The light's `extras.envbake` holds the bake's manifest (its `target` record, conventions,
source, roughness per level), which `check` reads.
"""
import math
import os

import numpy as np

from ..errors import InputError, UsageError
from ..io import gltf, gltf_ibl
from ..io.babylon_env import babylon_harmonics

def check_output(out_path):
    """The output's container ('.glb' or '.gltf'); UsageError when -o names neither."""
    if os.path.isdir(out_path):
        raise UsageError(f"{out_path}: is a folder; --target gltf writes one file, -o OUT.glb "
                         "or -o OUT.gltf")
    try:
        return gltf.container(out_path)
    except UsageError:
        raise UsageError(f"-o {out_path}: --target gltf writes OUT.glb (one file) or OUT.gltf "
                         "(with its images beside it)") from None


def read_model(into):
    """The model --into names (gltf.Gltf), or None."""
    if into is None:
        return None
    if os.path.splitext(os.fspath(into))[1].lower() not in gltf.EXTENSIONS:
        raise InputError(f"--into {into}: a glTF model is a .glb or .gltf file")
    return gltf.read(into)


def output_paths(out_path, model, levels):
    """Every file the bake writes (for refusing to write over an input)."""
    stem = os.path.splitext(os.path.basename(out_path))[0]
    folder = os.path.dirname(os.path.abspath(out_path))
    paths = [out_path]
    if gltf.container(out_path) == ".gltf":
        paths += [os.path.join(folder, f"{stem}_ibl", f"m{level}_{face}.png")
                  for level in range(levels) for face in gltf_ibl.FACE_FILES]
        if model is not None and model.binary is not None:
            paths.append(os.path.join(folder, f"{stem}.bin"))
    return paths


def lod_generation_scale(size, levels):
    """What Babylon's loader derives: (L - 1) / log2(N)."""
    return (levels - 1) / math.log2(size)


def babylon_roughness(size, levels):
    """Level l holds alpha = N^(l/(L-1) - 1), so that lod = s log2(N alpha) with s =
    (L-1)/log2 N reads it; level 0 (alpha = 1/N, a texel) unfiltered."""
    return [0.0] + [math.sqrt(size ** (level / (levels - 1) - 1.0)) for level in range(1, levels)]


def coefficients(irradiance_rows, convention):
    """irradianceCoefficients from envbake's E/pi SH rows (in the engine frame): A_l L_lm =
    pi x the rows, in Babylon's basis for 'babylon'."""
    rows = np.asarray(irradiance_rows, np.float64)[:9] * math.pi
    return babylon_harmonics(rows) if convention == "babylon" else rows


def irradiance_rows(coefficient_rows, convention):
    """envbake's E/pi rows of a light's irradianceCoefficients (the inverse of coefficients)."""
    rows = np.asarray(coefficient_rows, np.float64)
    if rows.shape != (9, 3) or not np.isfinite(rows).all():
        raise InputError("irradianceCoefficients must be 9 rows of 3 finite numbers")
    rows = rows / math.pi
    return babylon_harmonics(rows) if convention == "babylon" else rows


def light_index(model):
    if model is None:
        return 0
    lights = model.doc.get("extensions", {}).get(gltf_ibl.EXTENSION, {}).get("lights", [])
    return len(lights) if isinstance(lights, list) else 0


def record(out_path, model, chain, convention, into=None):
    """The manifest's record of the light."""
    size, levels = chain[0].shape[1], len(chain)
    out = {"file": os.path.basename(out_path), "kind": "gltf_light",
           "container": gltf.container(out_path)[1:], "extension": gltf_ibl.EXTENSION,
           "light": light_index(model), "convention": convention,
           "into": None if into is None else os.path.basename(os.fspath(into)),
           "face_size": size, "levels": levels,
           "image_type": ("image/png, Babylon's RGBD of L^(1/2.2), last row first"
                          if convention == "babylon" else "image/png, RGBD rgb/D = L, last row first"),
           "irradiance": ("irradianceCoefficients: A_l L_lm in Babylon's basis (Condon-Shortley "
                          "signs on l1-1, l11, l2-1, l21), rows l00 ... l22"
                          if convention == "babylon" else
                          "irradianceCoefficients: A_l L_lm in envbake's basis, rows l00 ... l22"),
           "intensity": 1.0, "rotation": [0.0, 0.0, 0.0, 1.0]}
    if convention == "babylon":
        out["lod_generation_scale"] = lod_generation_scale(size, levels)
        out["loader"] = "Babylon.js glTF loader (EXT_lights_image_based): scene.environmentTexture"
    return out


def write(out_path, model, stem, chain, irradiance, convention, manifest):
    """Write the glTF (and for a .gltf its images, and a .glb model's binary, beside it)."""
    codec = gltf_ibl.CODECS[convention]
    pngs = gltf_ibl.face_pngs(chain, codec, out_path)
    light = {"name": stem, "intensity": 1.0, "rotation": [0.0, 0.0, 0.0, 1.0],
             "irradianceCoefficients": coefficients(irradiance, convention).tolist(),
             "specularImageSize": int(chain[0].shape[1]),
             "extras": {"envbake": manifest}}
    doc, binary, files = gltf_ibl.add_light(model, out_path, light, pngs)
    gltf.write(out_path, doc, binary, files)
