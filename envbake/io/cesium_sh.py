"""CesiumJS's spherical harmonics for `ImageBasedLighting.sphericalHarmonicCoefficients`: nine
[r, g, b] rows, as JSON (NAME_sh.json) and as an ES module (NAME_sh.js) whose arrays go
straight into `new Cartesian3(...)`.

Cesium's shader (Shaders/Builtin/Functions/sphericalHarmonics.glsl, czm_sphericalHarmonics)
evaluates, at a unit direction n of the cube's frame,

    +------------------------------------------------------------------------------+
    |  E/pi(n) = max(0, c0 + c1 y + c2 z + c3 x + c4 xy + c5 yz + c6 (3z^2 - 1)    |
    |                   + c7 zx + c8 (x^2 - y^2))                                  |
    +------------------------------------------------------------------------------+

and multiplies the result by the diffuse colour (ImageBasedLightingStageFS.glsl): so c_k is
envbake's E/pi coefficient k times its basis constant (cmgen's pre-scaled SH, as Filament's).
Text in and out only: `read` parses and checks the shape, and never computes.
"""
import json

import numpy as np

from ..errors import InputError

ORDER = ("L00", "L1_1", "L10", "L11", "L2_2", "L2_1", "L20", "L21", "L22")
EVALUATES = ("E/pi(n) = max(0, c0 + c1 y + c2 z + c3 x + c4 xy + c5 yz + c6 (3z^2 - 1) + c7 zx "
             "+ c8 (x^2 - y^2)) (czm_sphericalHarmonics), n in the cube's frame")
KEY = "sphericalHarmonicCoefficients"


def _rows(coefficients):
    return ",\n".join(f"  {json.dumps([float(v) for v in row])}" for row in coefficients)


def encode_json(coefficients, version, source, window):
    """NAME_sh.json: the nine rows with what they are, one row a line."""
    head = {"envbake": version, "source": source, "target": "cesium", "order": list(ORDER),
            "evaluates": EVALUATES, "window": window}
    text = ",\n ".join(f"{json.dumps(k)}: {json.dumps(v)}" for k, v in head.items())
    return "{" + text + f",\n \"{KEY}\": [\n" + _rows(coefficients) + "\n ]}\n"


def encode_module(coefficients, version, source, specular_name):
    """NAME_sh.js: an ES module exporting the nine arrays and the cube's URL, resolved against
    the module's own (so the page may live anywhere)."""
    return (f"// envbake {version}: CesiumJS image-based lighting of {source}.\n"
            f"// {EVALUATES}.\n"
            "//   import { specularEnvironmentMaps, sphericalHarmonicCoefficients } from "
            "'./this file';\n"
            "//   new Cesium.ImageBasedLighting({ specularEnvironmentMaps,\n"
            "//     sphericalHarmonicCoefficients: sphericalHarmonicCoefficients.map("
            "(c) => new Cesium.Cartesian3(...c)) });\n"
            f"export const specularEnvironmentMaps = new URL({json.dumps(specular_name)}, "
            "import.meta.url).href;\n"
            f"export const {KEY} = [\n" + _rows(coefficients) + "\n];\n")


def read(path):
    """(coefficients (9, 3), window) of a NAME_sh.json; InputError for anything else."""
    try:
        with open(path, "rb") as f:
            doc = json.loads(f.read().decode("utf-8"))
        coefficients = np.asarray(doc[KEY], np.float64)
        window = doc.get("window", {"kind": "none"})
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputError(f"{path}: not a Cesium SH file of envbake ({type(exc).__name__}); make "
                         "one with `envbake bake IN --target cesium`") from None
    if coefficients.shape != (9, 3) or not np.isfinite(coefficients).all():
        raise InputError(f"{path}: '{KEY}' must hold 9 rows of 3 finite numbers")
    if not isinstance(window, dict):
        window = {"kind": "none"}
    return coefficients, window
