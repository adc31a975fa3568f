"""envbake: image-based lighting precomputation (SH irradiance, GGX prefiltered specular,
split-sum BRDF LUT) with every convention stated; see README.md and SPEC.md.

The public functions are imported lazily so that `import envbake` (and `envbake --help`)
neither imports numba nor compiles a kernel.
"""
from ._version import __version__
from .errors import EnvbakeError, InputError, LightTextureError, OutputError, ShapeError, UsageError

_LAZY = {
    "load_environment": ("api", "load_environment"),
    "Environment": ("sphere.environment", "Environment"),
    "write_cube": ("api", "write_cube"),
    "sh": ("api", "sh"),
    "irradiance": ("api", "irradiance"),
    "prefilter": ("api", "prefilter"),
    "brdf_lut": ("api", "brdf_lut"),
    "bake": ("api", "bake"),
    "BakeOptions": ("pipeline.options", "BakeOptions"),
    "check": ("api", "check"),
    "CheckResult": ("audit.check", "CheckResult"),
    "set_threads": ("api", "set_threads"),
    "frame_matrix": ("sphere.frames", "frame_matrix"),
    "ltc_tables": ("api", "ltc_tables"),
    "ltc_shade": ("api", "ltc_shade"),
    "polygon_irradiance": ("api", "polygon_irradiance"),
    "phong_polygon": ("api", "phong_polygon"),
    "phong_shade": ("api", "phong_shade"),
    "view": ("api", "view"),
    "shade_environment": ("api", "shade_environment"),
    **{name: ("api", name) for name in (
        "light_texture", "ltc_textured_shade", "ltc_disk_shade", "ltc_sphere_shade", "ltc_line_shade",
        "textured_irradiance", "disk_irradiance", "sphere_irradiance", "line_irradiance")},
    "SHCoefficients": ("api", "SHCoefficients"),
    "api": ("api", None),
}

__all__ = ["__version__", "EnvbakeError", "InputError", "OutputError", "UsageError", "ShapeError",
           "LightTextureError", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib
        module, attr = _LAZY[name]
        mod = importlib.import_module(f".{module}", __name__)
        value = mod if attr is None else getattr(mod, attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'envbake' has no attribute {name!r}")
