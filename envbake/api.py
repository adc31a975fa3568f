"""The Python API for build scripts, on one page; the command line is a thin layer over it.

    import envbake
    env = envbake.load_environment("sky.exr")
    coeffs = envbake.sh(env)                       # SHCoefficients
    irr = envbake.irradiance(env, size=32)         # (6, 32, 32, 3) E/pi
    spec = envbake.prefilter(env, size=256)        # list of (6, n, n, 3), one per roughness
    lut = envbake.brdf_lut(size=128)               # (128, 128, 2) scale, bias
    t1, t2 = envbake.ltc_tables(size=64)           # LTC tables for polygonal lights
    chain = envbake.light_texture("screen.png")    # a textured light's prefiltered chain
    envbake.bake("sky.exr", "out/")                # every file and manifest.json
    result = envbake.check("out/", "sky.exr")      # CheckResult: errors per level, verdict
    envbake.view("out/", "sky_view.html")          # the bake in one offline WebGL2 page
    L = envbake.shade_environment(spec, lut, n, v, 0.5, method="multitap", taps=4)

The work is done in pipeline/ (reading, the jobs, writing, bake), audit/ (check) and
render/ (previews); this module only gathers the public names.
"""
import os

from .pipeline.inputs import load_environment
from .pipeline.jobs import (SHCoefficients, brdf_lut, disk_irradiance, irradiance, light_texture,
                            line_irradiance, ltc_disk_shade, ltc_line_shade, ltc_shade,
                            ltc_sphere_shade, ltc_tables, ltc_textured_shade, phong_polygon,
                            phong_shade, polygon_irradiance, prefilter, set_threads, sh,
                            shade_environment, sphere_irradiance, textured_irradiance)
from .pipeline.options import BakeOptions
from .pipeline.outputs import write_cube

__all__ = ["load_environment", "write_cube", "SHCoefficients", "sh", "irradiance", "prefilter",
           "brdf_lut", "bake", "BakeOptions", "check", "set_threads", "ltc_tables", "ltc_shade",
           "polygon_irradiance", "phong_polygon", "phong_shade", "view", "shade_environment",
           "light_texture", "ltc_textured_shade", "ltc_disk_shade", "ltc_sphere_shade",
           "ltc_line_shade", "textured_irradiance", "disk_irradiance", "sphere_irradiance",
           "line_irradiance"]


def bake(inputs, out_dir, options=None, progress=None, **keywords):
    """Every output of envbake for one or more environments (a path, or a list: cube-map
    arrays), plus manifest.json, into out_dir; returns the manifest. `options` is a
    BakeOptions (envbake.BakeOptions, the defaults when None) and `keywords` replace its fields:
    bake("sky.exr", "out/sky", size=128, container="ktx2"). progress(label, level, done, total)."""
    from .pipeline.baking import bake as bake_all
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    return bake_all(list(inputs), out_dir, options, progress, **keywords)


def check(bake, source, **options):
    """A bake folder or file against the definitions evaluated on `source`: a CheckResult
    (audit/check.py) with the figures per level, the conventions found and the verdict."""
    from .audit.check import check as check_bake
    return check_bake(bake, source, **options)


def view(source, path, size=None, ltc=False, gpu_filter=False):
    """Write the offline WebGL2 viewer page (render/viewer.py) of `source` to `path`: a bake
    folder or its manifest.json, or an environment (an Environment or a file name) baked in
    memory with the defaults. `size` lowers the chain (the file is smaller); ltc=True fits
    LTC tables (about 20 s) for the area light when the bake has none; gpu_filter=True: the
    page holds level 0 only and filters the chain at load with `envbake fastfilter`'s passes."""
    from .pipeline.inputs import read_ltc_tables
    from .render.preview import bake_in_memory, load_bake
    from .render.viewer import write_view
    if isinstance(source, (str, os.PathLike)) and (os.path.isdir(source)
                                                   or os.fspath(source).lower().endswith(".json")):
        data = load_bake(source)
    else:
        env = load_environment(source) if isinstance(source, (str, os.PathLike)) else source
        data = bake_in_memory(env)
    tables = (read_ltc_tables(data.ltc_files[0]) if data.ltc_files else
              ltc_tables(64) if ltc else None)
    write_view(path, data, tables, size, gpu_filter)

