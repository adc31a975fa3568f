"""The single jobs of the Python API and the commands: SH, irradiance, prefilter, LUT.

Each takes an Environment (or a path, loaded with the defaults), checks its options, calls the
kernels of lighting/ and returns arrays; nothing here writes a file.
"""
import functools
import os
from dataclasses import dataclass

import numpy as np

from .._version import __version__
from ..config import IRRADIANCE_SIZE, SH_BANDS
from ..sphere.environment import Environment
from ..errors import UsageError
from ..io import sh_json
from ..lighting import harmonics
from ..lighting.polygon import ltc_shade, polygon_irradiance  # noqa: F401 - the public API
from ..lighting.phong import phong_polygon, phong_shade  # noqa: F401 - the public API
from ..lighting.ellipse import (disk_irradiance, ltc_disk_shade, ltc_sphere_shade,  # noqa: F401
                                sphere_irradiance)
from ..lighting.line import line_irradiance, ltc_line_shade  # noqa: F401 - the public API
from ..lighting.textured import ltc_textured_shade, textured_irradiance  # noqa: F401


def set_threads(threads):
    """Cap the worker threads of envbake's kernels (numba); results do not depend on it."""
    import numba
    from .. import threads as worker_threads
    worker_threads.set_count(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))


def environment(env):
    """An Environment as given, or loaded from a path with the defaults."""
    if isinstance(env, Environment):
        return env
    from .inputs import load_environment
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
                "basis": harmonics.BASIS_SENTENCE, "window": self.window,
                "radiance": self.radiance.tolist(), "irradiance": self.irradiance.tolist()}

    def to_json(self):
        """The SH JSON of SPEC.md, one [r, g, b] row per line (repr floats: exact round trip)."""
        return sh_json.encode(self.to_dict())

    @classmethod
    def from_json(cls, path):
        return cls(*sh_json.read(os.fspath(path)))


def sh(env, bands=SH_BANDS, window="auto", strength=None):
    """SH coefficients of an environment (Environment or path)."""
    env = environment(env)
    radiance = harmonics.project(env, bands)
    win = harmonics.resolve_window(radiance, window, strength)
    return SHCoefficients(bands, radiance, harmonics.irradiance_coefficients(radiance, win), win,
                          env.source)


def irradiance(env=None, size=IRRADIANCE_SIZE, method="sh", window="auto", strength=None,
               coefficients=None, bands=SH_BANDS, lattice="gl"):
    """Irradiance cube map E/pi, (6, size, size, 3) on `lattice` ('gl' for DDS and KTX2,
    'exr' for OpenEXR cubes). method 'sh' evaluates the (windowed) SH, from `coefficients`
    when given; 'exact' convolves the environment with the clamped cosine."""
    if method == "exact":
        if env is None:
            raise UsageError("--method exact needs the environment, not only SH coefficients")
        env = environment(env)
        return harmonics.exact_irradiance(env, size, lattice)
    if method != "sh":
        raise UsageError(f"--method {method!r} is not one of sh, exact")
    if coefficients is None:
        if env is None:
            raise UsageError("irradiance needs an environment or SH coefficients")
        coefficients = sh(env, bands, window, strength)
    return harmonics.evaluate_cube(coefficients.irradiance, size, lattice)


def prefilter(env, size=256, levels=None, samples=None, source_size=None, clamp=None,
              progress=None, lattice="gl", lobe="ggx", phong_exponents=None, roughness=None,
              method="accurate"):
    """The prefiltered specular mip chain: a list of (6, n, n, 3) on `lattice`, level i of L
    holding GGX at perceptual roughness i/(L-1) (or roughness[i]: an engine's mapping), or
    with lobe='phong' the normalised Phong lobe of phong_exponents[i] (default cmft's
    phongbrdf mapping, 2^(10 (1 - i/(L-1)) + 1)). method 'fast': the runtime probe filter's
    CPU twin (lighting/fastfilter.py; GGX, a 256 face and 6 levels), what its GPU passes make."""
    from ..lighting.specular import prefilter_environment
    if method == "fast":
        from ..lighting.fastfilter import prefilter_fast
        for name, given in (("--samples", samples is not None), ("--source-size", source_size is not None),
                            (f"--lobe {lobe}", lobe != "ggx"), ("an engine's roughness mapping", roughness is not None)):
            if given:
                raise UsageError(f"{name} does not go with --method fast: its fitted taps hold GGX at "
                                 "roughness i/(L-1); drop it, or use --method accurate")
        return prefilter_fast(environment(env), size=size, levels=levels, clamp=clamp,
                              progress=progress, lattice=lattice)
    if method != "accurate":
        raise UsageError(f"--method {method!r} is not one of accurate, fast")
    return prefilter_environment(environment(env), size=size, levels=levels, samples=samples,
                                 source_size=source_size, clamp=clamp, progress=progress,
                                 lattice=lattice, lobe=lobe, exponents=phong_exponents,
                                 roughness=roughness)


def brdf_lut(size=128, samples=None, multiscatter=False, cloth=False):
    """The split-sum BRDF LUT, (size, size, C): column NoV, row perceptual roughness."""
    from ..lighting.lut import brdf_lut as lut
    return lut(size=size, samples=samples, multiscatter=multiscatter, cloth=cloth)


def ltc_tables(size=64):
    """The two LTC tables for GGX, (size, size, 4) float32 each (lighting/ltc.py); fitted
    once per size in a process (the fit is deterministic), copies returned."""
    return tuple(t.copy() for t in _fitted_ltc(size))


@functools.lru_cache(maxsize=4)
def _fitted_ltc(size):
    from ..lighting.ltc import ltc_tables as fit
    return fit(size)


def shade_environment(chain, lut, normal, view, roughness, method="split-sum", taps=None):
    """What a shader computes for the specular of a GGX surface with F = 1 from a chain
    (`prefilter`'s list of levels) and the BRDF LUT, at unit normals and views (..., 3) and
    roughness (scalar or (...)): method "split-sum", "dominant" (Frostbite's direction) or
    "multitap" with envbake's table of `taps` = 2, 3 or 4 (default 4) taps, or a table array
    (G, G, K, 3). Trilinear, seamless chain lookups, as a GPU does (lighting/specular_lookup.py)."""
    from ..lighting.multitap import table_for
    from ..lighting.specular_lookup import shade
    table = None
    if method == "multitap":
        table = (table_for(len(chain), taps or 4, what="shade_environment")
                 if taps is None or isinstance(taps, int) else taps)
    return shade(chain, lut, normal, view, roughness, method, table)


def read_light(path):
    """The linear RGB (h, w, 3) of a light texture file: OpenEXR and HDR as stored, integer
    images (PNG, JPEG, TIFF ...) decoded from sRGB."""
    from ..io.images import read_image
    from ..lighting.light_texture import check_light, srgb_to_linear
    image = read_image(path)
    pixels = image.pixels
    if image.pixel_type.startswith(("uint", "int")):
        pixels = srgb_to_linear(pixels)
    return check_light(pixels, os.fspath(path))


def light_texture(image, levels=None):
    """The prefiltered chain of a textured area light (lighting/light_texture.py): `image` an
    array (h, w, 3 or 4; linear RGB, alpha ignored) or an image file; a list of
    (h >> k, w >> k, 4) float32 levels, RGB = the filtered light, A = the filtered coverage.
    levels: how many (default: down to 1 x 1)."""
    from ..lighting.light_texture import check_light, light_chain
    rgb = read_light(image) if isinstance(image, (str, bytes, os.PathLike)) else check_light(image)
    return light_chain(rgb, levels)
