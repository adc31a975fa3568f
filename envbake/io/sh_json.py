"""The SH JSON file of SPEC.md: one object, or an array of them for several inputs.

Text in and out only: `encode` lays a dict out one [r, g, b] row per line (repr floats, an
exact round trip); `read` parses and checks the shape, and never computes.
"""
import json

import numpy as np

from ..errors import InputError

_ROWS = ("radiance", "irradiance")


def encode(doc):
    """One SH JSON object as text, its coefficient rows one per line."""
    head = ",\n ".join(f"{json.dumps(k)}: {json.dumps(v)}" for k, v in doc.items() if k not in _ROWS)
    rows = {k: ",\n  ".join(json.dumps(r) for r in doc[k]) for k in _ROWS}
    return ("{" + head + ",\n \"radiance\": [\n  " + rows["radiance"] + "\n ],\n"
            " \"irradiance\": [\n  " + rows["irradiance"] + "\n ]}\n")


def encode_many(docs):
    """The file for one input (an object) or several (an array of objects)."""
    if len(docs) == 1:
        return encode(docs[0])
    return "[\n" + ",\n".join(encode(d).rstrip() for d in docs) + "\n]\n"


def read(path, index=0):
    """(bands, radiance (bands^2, 3), irradiance (bands^2, 3), window, source) of an SH JSON
    file (its object `index` when it holds an array); InputError for anything else."""
    try:
        with open(path, "rb") as f:
            doc = json.loads(f.read().decode("utf-8"))
        if isinstance(doc, list) and doc:
            doc = doc[index]
        radiance = np.asarray(doc["radiance"], np.float64)
        irradiance = np.asarray(doc["irradiance"], np.float64)
        bands = int(doc["bands"])
        window = doc.get("window", {"kind": "none"})
        source = doc.get("source", str(path))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, not an SH JSON file") from None
    except (OSError, ValueError, KeyError, TypeError, IndexError, OverflowError) as exc:
        raise InputError(f"{path}: not an envbake SH JSON file ({type(exc).__name__}: "
                         f"{str(exc)[:80]}); make one with `envbake sh IN -o sh.json`") from None
    if not 1 <= bands <= 8 or radiance.shape != (bands * bands, 3) or \
            irradiance.shape != (bands * bands, 3):
        raise InputError(f"{path}: 'bands' must be 1 to 8 and 'radiance' and 'irradiance' must "
                         "hold bands^2 rows of [r, g, b]")
    if not (np.isfinite(radiance).all() and np.isfinite(irradiance).all()):
        raise InputError(f"{path}: SH coefficients must be finite numbers")
    if not isinstance(window, dict) or not isinstance(window.get("kind", "none"), str):
        raise InputError(f"{path}: 'window' must be an object such as {{\"kind\": \"none\"}}")
    return bands, radiance, irradiance, window, str(source)
