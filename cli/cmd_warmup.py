"""envbake warmup: compile every kernel into numba's cache, in parallel processes, then exit.

numba compiles a kernel the first time a process calls it and keeps the machine code in its
cache (NUMBA_CACHE_DIR, or __pycache__ beside envbake's modules, or ~/.cache/numba; see
docs/pipelines.md). warmup runs every command's code paths on tiny inputs it makes in a
temporary folder, so that later commands only load the kernels: a Docker image, a CI cache or
a farm node pays the compile once, at build time. A test (tests/test_warmup.py) holds every
kernel in envbake to being compiled here, and the commands after it to compiling nothing.
"""
import io
import os
import sys
import time

import click

# The command lines warmup runs, by name: (the jobs it waits for, argv). {dir} is its
# temporary folder, ll.exr a tiny latlong in it. A job starts once the jobs it waits for are
# done (files they write, kernels they compile, which it then loads from the cache: a kernel
# compiles once, in one process), the first in this order first; the longest come first.
# A job is a command line, or the name of a function here for the kernels only the Python API
# reaches. A new kernel needs a job that reaches it (tests/test_warmup.py checks).
JOBS = {
    "cube": ((), ["convert", "{dir}/ll.exr", "-o", "{dir}/cube.dds", "--layout", "cube",
                  "--size", "8"]),
    "ltc": ((), ["ltc", "-o", "{dir}/ltc.dds", "--size", "4"]),
    "sh": ((), ["sh", "{dir}/ll.exr", "-o", "{dir}/sh.json"]),
    "lut": ((), ["lut", "-o", "{dir}/lut.dds", "--size", "4", "--samples", "8"]),
    "cube_exr": (("cube",), ["convert", "{dir}/ll.exr", "-o", "{dir}/cube.exr", "--layout",
                             "cube", "--size", "8"]),
    "bake": (("cube_exr", "sh", "lut"), ["bake", "{dir}/ll.exr", "-o", "{dir}/bake", "--size",
                                         "128", "--source-size", "128"]),
    "preview": (("bake",), ["preview", "{dir}/bake", "-o", "{dir}/preview.png", "--width", "96"]),
    "check": (("bake",), ["check", "{dir}/bake", "-s", "{dir}/ll.exr"]),
    "bake_cube": (("bake",), ["bake", "{dir}/cube.dds", "-o", "{dir}/bake_cube", "--size", "8"]),
    "hcross": (("cube_exr",), ["convert", "{dir}/ll.exr", "-o", "{dir}/hcross.exr", "--layout",
                               "hcross", "--size", "8"]),
    "bake_phong": (("bake", "hcross"), ["bake", "{dir}/hcross.exr", "-o", "{dir}/bake_phong",
                                        "--size", "8", "--lobe", "phong",
                                        "--irradiance-method", "exact"]),
    "bake_exr": (("bake",), ["bake", "{dir}/cube.exr", "-o", "{dir}/bake_exr", "--size", "8",
                             "--container", "exr"]),
    "check_exr": (("check", "bake_exr"), ["check", "{dir}/bake_exr", "-s", "{dir}/cube.exr"]),
    "lut_cloth": (("lut",), ["lut", "-o", "{dir}/lut_cloth.dds", "--size", "4", "--samples", "8",
                             "--multiscatter", "--cloth"]),
    "irradiance": (("sh",), ["irradiance", "{dir}/ll.exr", "-o", "{dir}/irradiance.dds",
                             "--size", "4"]),
    "latlong": (("cube_exr",), ["convert", "{dir}/cube.dds", "-o", "{dir}/ll2.exr", "--layout",
                                "latlong"]),
    "view": (("preview",), ["view", "{dir}/bake", "-o", "{dir}/view.html", "--size", "16"]),
    "fast": (("bake",), ["prefilter", "{dir}/ll.exr", "-o", "{dir}/fast.dds", "--method", "fast"]),
    "info": (("bake",), ["info", "{dir}/bake/specular.dds", "{dir}/cube.exr"]),
    "area": ((), ["preview", "{dir}/tables.dds", "-o", "{dir}/area.png", "--width", "96"]),
    "methods": (("preview",), ["preview", "{dir}/ll.exr", "--compare-methods", "-o",
                               "{dir}/methods.png", "--width", "96"]),
    "api": (("area",), "api_kernels"),     # the Python API's own (api_kernels below)
}


@click.command("warmup")
@click.option("-j", "--jobs", type=click.IntRange(1, 256), default=None,
              help="Processes compiling at once (default: one per core).")
def command(jobs):
    """Compile every kernel into numba's cache, in parallel processes, then exit.

    Later commands load the kernels instead of compiling them (seconds less on every first
    run). Run it where the cache will live: in a Dockerfile after `pip install`, or at the
    start of a CI job whose cache folder is kept (see docs/pipelines.md).

    \b
      $ envbake warmup
      $ NUMBA_CACHE_DIR=/opt/envbake/numba envbake warmup
    """
    import logging
    import tempfile
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context
    log = logging.getLogger("envbake")
    jobs = jobs or os.cpu_count() or 1
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="envbake-warmup-") as tmp:
        _tiny_inputs(tmp)
        # spawn: each worker a fresh interpreter (no inherited threads or numba state)
        with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
            for name, argv, seconds, compiled in _schedule(pool, tmp):
                shown = argv if isinstance(argv, str) else " ".join(argv)
                log.info(f"warmup: {shown.replace(tmp + os.sep, '')}: {seconds:.1f} s, "
                         f"compiled {', '.join(compiled) or 'nothing'}")
    log.info(f"warmup: every kernel compiled in {time.perf_counter() - start:.1f} s")


def _schedule(pool, folder):
    """Run JOBS on the pool, each once the jobs it waits for are done; yield (name, argv,
    seconds, kernels compiled) as they finish."""
    from concurrent.futures import FIRST_COMPLETED, wait
    from envbake.errors import EnvbakeError
    waiting, running, done = dict(JOBS), {}, set()
    while waiting or running:
        for name, (after, argv) in list(waiting.items()):
            if done.issuperset(after):
                argv = (f"{argv} {folder}" if isinstance(argv, str) else
                        [a.replace("{dir}", folder) for a in argv])
                running[pool.submit(_run, argv)] = name
                del waiting[name]
        finished, _ = wait(running, return_when=FIRST_COMPLETED)
        for future in finished:
            name = running.pop(future)
            argv, seconds, compiled, error = future.result()
            if error:
                shown = argv if isinstance(argv, str) else "envbake " + " ".join(argv)
                raise EnvbakeError(f"warmup: `{shown}` failed: {error}")
            done.add(name)
            yield name, argv, seconds, compiled


def _tiny_inputs(folder):
    """ll.exr: a 32 x 16 float latlong with a bright texel (a sun for the hot-point split);
    tables_1.dds, tables_2.dds: 4 x 4 LTC tables of the identity (the area light's kernels
    need tables, not a 20 s fit)."""
    import numpy as np
    from envbake.io.images import write_image
    from envbake.pipeline.outputs import write_ltc
    ll = np.full((16, 32, 3), 0.5, np.float32)
    ll[4, 8] = 1000.0
    write_image(os.path.join(folder, "ll.exr"), ll, "float")
    identity = np.tile(np.array([1.0, 0.0, 0.0, 1.0], np.float32), (4, 4, 1))
    write_ltc(os.path.join(folder, "tables.dds"), (identity, identity))


def api_kernels(folder):
    """The polygonal-light functions of the Python API, which no command calls on its own."""
    import numpy as np
    import envbake
    from envbake.pipeline.inputs import read_ltc_tables
    quad = [[-1.0, -1.0, 2.0], [1.0, -1.0, 2.0], [1.0, 1.0, 2.0], [-1.0, 1.0, 2.0]]
    envbake.polygon_irradiance([0.0, 0.0, 1.0], quad)
    envbake.phong_polygon(quad, [0.0, 0.0, 1.0], 8.0, normal=[0.0, 0.0, 1.0])
    envbake.phong_shade([0.0, 0.0, 1.0], [0.0, 0.6, 0.8], 8.0, quad)
    tables = read_ltc_tables(os.path.join(folder, "tables.dds"))
    n, v = [0.0, 0.0, 1.0], [0.0, 0.6, 0.8]
    envbake.ltc_shade(tables, n, v, 0.5, quad)
    centre, u, w = [0.0, 0.0, 2.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.0]
    envbake.ltc_disk_shade(tables, n, v, 0.5, centre, u, w)
    envbake.ltc_sphere_shade(tables, n, v, 0.5, centre, 0.5)
    envbake.ltc_line_shade(tables, n, v, 0.5, [-1.0, 0.0, 2.0], [1.0, 0.0, 2.0], 0.05)
    envbake.disk_irradiance(n, centre, u, w)
    envbake.sphere_irradiance(n, centre, 0.5)
    envbake.line_irradiance(n, [-1.0, 0.0, 2.0], [1.0, 0.0, 2.0], 0.05)
    chain = envbake.light_texture(np.ones((4, 4, 3), np.float32))
    envbake.ltc_textured_shade(tables, chain, n, v, 0.5, quad)
    envbake.textured_irradiance(chain, n, quad)
    # the PlayCanvas target's prefilter at given directions (bake --target playcanvas is slow)
    from envbake.lighting.specular import prefilter_directions
    from envbake.pipeline.inputs import load_environment
    env = load_environment(os.path.join(folder, "ll.exr"))
    many = np.tile([[0.0, 1.0, 0.0]], (6600, 1))       # enough for the sampled (narrow) path
    prefilter_directions(env, [(many, 0.1)], size=8, source_size=128)


def _run(argv):
    """One command line in a worker process, its output to /dev/null: (argv, seconds, the
    kernels it compiled, error message or None)."""
    from numba.core import event
    from envbake.cli.main import cli
    compiled, depth = [], []

    class Compiles(event.Listener):
        def on_start(self, ev):
            depth.append(ev)

        def on_end(self, ev):
            depth.pop()
            if not depth:
                compiled.append(ev.data["dispatcher"].py_func.__name__)

    start = time.perf_counter()
    error = None
    stdout, stderr = sys.stdout, sys.stderr
    with open(os.devnull, "w") as devnull, event.install_listener("numba:compile", Compiles()):
        sys.stdout = devnull
        sys.stderr = messages = io.StringIO()
        try:
            if isinstance(argv, str):
                name, folder = argv.split(" ", 1)
                globals()[name](folder)
            else:
                cli.main(args=["-q", *argv], prog_name="envbake", standalone_mode=False)
        except SystemExit as exc:
            lines = messages.getvalue().strip().splitlines()
            error = (lines[-1] if lines else f"exit status {exc.code}") if exc.code else None
        except Exception as exc:   # noqa: BLE001 - reported by the parent, one line
            error = f"{type(exc).__name__}: {exc}"
        finally:
            sys.stdout, sys.stderr = stdout, stderr
    return argv, time.perf_counter() - start, compiled, error
