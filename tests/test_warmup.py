"""`envbake warmup`: every kernel compiled into numba's cache, and nothing compiled after it.

One warmup into an empty NUMBA_CACHE_DIR (a module fixture), then: every numba kernel in
envbake has its cache index there, and the commands a pipeline runs leave the cache as it
was (a compile would save a new index or rewrite one)."""
import glob
import importlib
import os
import pkgutil
import subprocess
import sys

import pytest

from conftest import REPO

# Kernels no command and no API function calls: tests' and tools/' own (tools/fit_multitap.py
# fits the multi-tap tables), and the B-spline pyramid's transpose (impulse responses, for
# tests). A kernel here that warmup does compile fails the test: take it out.
NOT_IN_COMMANDS = {
    "multitap._level_kernel", "multitap.tap_kernel", "multitap.spike_mass", "multitap._hammersley",
    "multitap._solve", "multitap._constrained_least_squares", "multitap._weights_and_error",
    "multitap._nelder_mead",
    "bspline._scatter_down",
    "sampling.ggx_half_vector_pdf", "sampling.invert_ggx_half_vector", "resample.sample_latlong",
    "ltc.ltc_sample", "resample.sample_cube", "geometry.direction_to_latlong",
}
SKY = os.path.join(REPO, "data_synthetic", "sky_sun.hdr")


def envbake(args, cache, cwd):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    r = subprocess.run([exe, *args], capture_output=True, text=True, env=env, cwd=cwd)
    assert r.returncode == 0, f"envbake {' '.join(args)}: {r.stderr}"
    return r


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    root = tmp_path_factory.mktemp("warmup")
    cache = str(root / "numba")
    envbake(["-v", "warmup"], cache, str(root))
    return cache, root


def kernels():
    """Every numba dispatcher defined in envbake: {'module.qualname-line': name}, the module
    by its file's name, as numba names the cache files."""
    import envbake
    from numba.core.dispatcher import Dispatcher
    found = {}
    for info in pkgutil.walk_packages(envbake.__path__, "envbake."):
        module = importlib.import_module(info.name)
        stem = os.path.splitext(os.path.basename(module.__file__))[0]
        for value in vars(module).values():
            if isinstance(value, Dispatcher) and value.py_func.__module__ == module.__name__:
                f = value.py_func
                found[f"{stem}.{f.__qualname__}-{f.__code__.co_firstlineno}"] = f"{stem}.{f.__qualname__}"
    return found


def cache_state(cache):
    return {p: (os.stat(p).st_mtime_ns, os.stat(p).st_size)
            for p in glob.glob(os.path.join(cache, "**", "*.nb*"), recursive=True)}


def test_warmup_compiles_every_kernel(warm):
    cache, _ = warm
    indexed = {os.path.basename(p).rsplit(".py", 1)[0]
               for p in glob.glob(os.path.join(cache, "**", "*.nbi"), recursive=True)}
    found = kernels()
    assert len(found) > 50
    missing = sorted(name for key, name in found.items()
                     if key not in indexed and name not in NOT_IN_COMMANDS)
    assert not missing, f"warmup does not compile {missing}: add a job to cli/cmd_warmup.py"
    stale = sorted(name for key, name in found.items() if key in indexed and name in NOT_IN_COMMANDS)
    assert not stale, f"warmup compiles {stale}: take them out of NOT_IN_COMMANDS"


def test_commands_after_warmup_compile_nothing(warm):
    cache, root = warm
    before = cache_state(cache)
    assert before
    out = str(root / "after")
    runs = [["bake", SKY, "-o", os.path.join(out, "bake")],
            ["--threads", "1", "sh", SKY, "-o", os.path.join(out, "sh.json")],
            ["irradiance", SKY, "-o", os.path.join(out, "irradiance.ktx2")],
            ["prefilter", SKY, "-o", os.path.join(out, "specular.exr"), "--size", "64"],
            ["prefilter", SKY, "-o", os.path.join(out, "fast.dds"), "--method", "fast"],
            ["lut", "-o", os.path.join(out, "lut.dds")],
            ["convert", SKY, "-o", os.path.join(out, "cube.dds"), "--layout", "cube", "--size", "64"],
            ["bake", os.path.join(out, "cube.dds"), "-o", os.path.join(out, "bake_cube"),
             "--size", "64", "--container", "ktx2"],
            ["check", os.path.join(out, "bake"), "-s", SKY],
            ["info", os.path.join(out, "bake", "specular.dds")]]
    for args in runs:
        envbake(args, cache, str(root))
        after = cache_state(cache)
        changed = sorted(os.path.basename(p) for p in after if after[p] != before.get(p))
        assert not changed, f"envbake {' '.join(args)} compiled after warmup: {changed}"
