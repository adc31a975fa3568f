"""The Python API for build scripts; the command line is a thin layer over these functions.

    import envbake
    env = envbake.load_environment("sky.exr")
    coeffs = envbake.sh(env)                       # SHCoefficients
    irr = envbake.irradiance(env, size=32)         # (6, 32, 32, 3) E/pi
    spec = envbake.prefilter(env, size=256)        # list of (6, n, n, 3), one per roughness
    lut = envbake.brdf_lut(size=128)               # (128, 128, 2) scale, bias
    envbake.bake("sky.exr", "out/")                # every file and manifest.json
"""
import json
import os
from dataclasses import dataclass

import numpy as np

from . import harmonics as _sh
from ._version import __version__
from .config import IRRADIANCE_SIZE, SH_BANDS
from .environment import Environment
from .errors import UsageError


def set_threads(threads):
    """Cap the worker threads of envbake's kernels (numba); results do not depend on it."""
    import numba
    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))


def _environment(env):
    if isinstance(env, Environment):
        return env
    from .files import load_environment
    return load_environment(env)


@dataclass
class SHCoefficients:
    """radiance: unwindowed L_lm (bands^2, 3); irradiance: (A_l/pi) w_l L_lm, which evaluates
    to the stored irradiance E/pi; window: what was applied."""
    bands: int
    radiance: np.ndarray
    irradiance: np.ndarray
    window: dict
    source: str = "<memory>"

    def to_dict(self):
        return {"envbake": __version__, "source": self.source, "bands": self.bands,
                "basis": _sh.BASIS_SENTENCE, "window": self.window,
                "radiance": self.radiance.tolist(), "irradiance": self.irradiance.tolist()}

    def to_json(self):
        """The SH JSON of SPEC.md, one [r, g, b] row per line (repr floats: exact round trip)."""
        d = self.to_dict()
        head = ",\n ".join(f"{json.dumps(k)}: {json.dumps(v)}" for k, v in d.items()
                           if k not in ("radiance", "irradiance"))
        rows = {k: ",\n  ".join(json.dumps(r) for r in d[k]) for k in ("radiance", "irradiance")}
        return ("{" + head + ",\n \"radiance\": [\n  " + rows["radiance"] + "\n ],\n"
                " \"irradiance\": [\n  " + rows["irradiance"] + "\n ]}\n")

    @classmethod
    def from_json(cls, path):
        from .errors import InputError
        try:
            with open(path) as f:
                d = json.load(f)
            radiance = np.asarray(d["radiance"], np.float64)
            irradiance = np.asarray(d["irradiance"], np.float64)
            bands = int(d["bands"])
        except FileNotFoundError:
            raise InputError(f"{path}: no such file") from None
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"{path}: not an envbake SH JSON file ({exc}); make one with "
                             "`envbake sh IN -o sh.json`") from None
        if radiance.shape != (bands * bands, 3) or irradiance.shape != (bands * bands, 3):
            raise InputError(f"{path}: 'radiance' and 'irradiance' must hold bands^2 = "
                             f"{bands * bands} rows of [r, g, b]")
        return cls(bands, radiance, irradiance, d.get("window", {"kind": "none"}),
                   d.get("source", str(path)))


def sh(env, bands=SH_BANDS, window="auto", strength=None):
    """SH coefficients of an environment (Environment or path)."""
    env = _environment(env)
    radiance = _sh.project(env.kind, env.pixels, bands)
    win = _sh.resolve_window(radiance, window, strength)
    return SHCoefficients(bands, radiance, _sh.irradiance_coefficients(radiance, win), win,
                          env.source)


def irradiance(env=None, size=IRRADIANCE_SIZE, method="sh", window="auto", strength=None,
               coefficients=None, bands=SH_BANDS):
    """Irradiance cube map E/pi, (6, size, size, 3). method 'sh' evaluates the (windowed) SH,
    from `coefficients` when given; 'exact' convolves the environment with the clamped cosine."""
    if method == "exact":
        if env is None:
            raise UsageError("--method exact needs the environment, not only SH coefficients")
        env = _environment(env)
        return _sh.exact_irradiance(env.kind, env.pixels, size)
    if method != "sh":
        raise UsageError(f"--method {method!r} is not one of sh, exact")
    if coefficients is None:
        if env is None:
            raise UsageError("irradiance needs an environment or SH coefficients")
        coefficients = sh(env, bands, window, strength)
    return _sh.evaluate_cube(coefficients.irradiance, size)


def prefilter(env, size=256, levels=None, samples=None, source_size=None, clamp=None,
              progress=None):
    """The GGX-prefiltered specular mip chain: a list of (6, n, n, 3), level i of L holding
    perceptual roughness i/(L-1)."""
    from .specular import prefilter_environment
    return prefilter_environment(_environment(env), size=size, levels=levels, samples=samples,
                                 source_size=source_size, clamp=clamp, progress=progress)


def brdf_lut(size=128, samples=None, multiscatter=False, cloth=False):
    """The split-sum BRDF LUT, (size, size, C): column NoV, row perceptual roughness."""
    from .lut import brdf_lut as _lut
    return _lut(size=size, samples=samples, multiscatter=multiscatter, cloth=cloth)


def bake(inputs, out_dir, **options):
    """Every output of envbake for one or more environments, plus manifest.json."""
    from .baking import bake as _bake
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    return _bake(list(inputs), out_dir, **options)
