"""Level 0 and huge inputs: `python benchmarks/level0.py [--quick] [--huge] [--output FILE]`,
with envbake installed; writes benchmarks/level0_results.md (run.py calls run()).

- compile: each of level 0's kernels on an empty NUMBA_CACHE_DIR, in a fresh process;
- level 0: to_cube 1024x512 -> 256 (box overlaps) and 512x256 -> 256 (the bilinear
  interpolant), the first call in a process (weights built) and the next (applied only);
- accuracy: level 0 of the 18 photographed HDRIs (512x256, and 1024x512 by bilinear 2x
  upsampling: the package holds them at 512x256 only) against tests/naive.py's area average,
  read both ways, and how far the two readings are apart;
- huge inputs: `bake` of generated 4096x2048 .. 16384x8192 float EXRs (32768x16384 with
  --huge), whole process: wall time and peak RSS, beside the `--baseline` pipeline (default
  main) in the same run; outputs of the strip path byte-identical to the whole-image path.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
INPUTS = os.path.join(HERE, "inputs")
sys.path.insert(0, os.path.join(REPO, "data_synthetic"))
sys.path.insert(0, os.path.join(REPO, "tests"))
sys.path.insert(0, HERE)


# --------------------------------------------------------------------------- inputs

def huge_input(width, negatives=False, rows=256):
    """benchmarks/inputs/sky<width>[_neg].exr: data_synthetic's sky with a sun at `width`
    (float, written a strip of rows at a time, never whole in memory); with negatives, a band
    of small negative texels (what a denoiser leaves) for the reader to clamp."""
    import numpy as np
    import OpenImageIO as oiio
    from generate import sky, sky_with_sun
    from envbake.sphere.geometry import latlong_directions
    path = os.path.join(INPUTS, f"sky{width}{'_neg' if negatives else ''}.exr")
    if os.path.exists(path):
        return path
    os.makedirs(INPUTS, exist_ok=True)
    height = width // 2
    mean = float(sky(latlong_directions(1024, 512)).mean())
    spec = oiio.ImageSpec(width, height, 3, "float")
    spec.attribute("compression", "zip")
    out = oiio.ImageOutput.create(path + ".tmp.exr")
    out.open(path + ".tmp.exr", spec)
    u = (np.arange(width) + 0.5) / width
    for y0 in range(0, height, rows):
        v = (np.arange(y0, min(height, y0 + rows)) + 0.5) / height
        phi, theta = (2 * u[None, :] - 1) * math.pi, v[:, None] * math.pi
        st = np.sin(theta)
        d = np.stack(np.broadcast_arrays(st * np.sin(phi), np.cos(theta), -st * np.cos(phi)), -1)
        strip = sky_with_sun(d, mean)
        if negatives:
            strip[(np.arange(len(v)) + y0) % 97 == 0] *= -0.01
        out.write_scanlines(y0, y0 + len(v), 0, np.ascontiguousarray(strip, np.float32))
    out.close()
    os.replace(path + ".tmp.exr", path)
    return path


def upsampled(img):
    """A latlong's bilinear 2x upsampling (texel centres, wrapping in u, clamped in v)."""
    import numpy as np
    h, w = img.shape[:2]
    fx = (np.arange(2 * w) + 0.5) / 2 - 0.5
    fy = np.clip((np.arange(2 * h) + 0.5) / 2 - 0.5, 0, h - 1)
    x0 = np.floor(fx).astype(int)
    ax = (fx - x0)[None, :, None]
    x0 %= w
    x1 = (x0 + 1) % w
    y0 = np.minimum(np.floor(fy).astype(int), h - 2)
    ay = (fy - y0)[:, None, None]
    return ((img[y0][:, x0] * (1 - ax) + img[y0][:, x1] * ax) * (1 - ay)
            + (img[y0 + 1][:, x0] * (1 - ax) + img[y0 + 1][:, x1] * ax) * ay).astype(np.float32)


# --------------------------------------------------------------------------- compile and time

COMPILE = r'''
import json, math, sys, time
import numpy as np
from envbake.sphere import overlap, resample
edges = resample.lattice_edges(4, "gl")
one = np.zeros(1, np.int64)
kernels = {}
def first(name, call):
    w, c = time.perf_counter(), time.process_time()
    call()
    kernels[name] = (time.perf_counter() - w, time.process_time() - c)
first("_box_entries", lambda: overlap.box_weights(32, 16, -math.pi, one + 2, edges[one], edges[one + 1],
                                                  edges[one], edges[one + 1]))
weights = resample._latlong_weights(32, 16, -math.pi, 4, "gl", resample.BOX)
first("apply_orbits", lambda: resample._apply(overlap.GATHER, weights, 4, 32, 16,
                                              np.empty((96, 3), np.float32), np.ones((512, 3), np.float32),
                                              np.zeros((1, 4))))
first("_downsample_latlong_rows", lambda: resample.downsample_latlong(np.ones((8, 16, 3), np.float32)))
print(json.dumps(kernels))
'''

LEVEL0 = r'''
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
from generate import sky_sun_latlong
from envbake.sphere.resample import Source, to_cube
# the level-0 call as each pipeline makes it (before this one: 4 x 4 bilinear sub-samples)
kw = {"min_samples": 4} if "min_samples" in to_cube.__code__.co_varnames else {}
to_cube(Source("latlong", np.ones((64, 128, 3), np.float32)), 16, **kw)      # kernels loaded
to_cube(Source("latlong", np.ones((16, 32, 3), np.float32)), 16, **kw)
img = sky_sun_latlong(int(sys.argv[2]))
out = []
for _ in range(2):
    w, c = time.perf_counter(), time.process_time()
    to_cube(Source("latlong", img), 256, **kw)
    out.append((time.perf_counter() - w, time.process_time() - c))
print(json.dumps(out))
'''


BASELINE_COMPILE = r'''
import json, time
import numpy as np
from envbake.sphere.resample import Source, to_cube
kw = {"min_samples": 4} if "min_samples" in to_cube.__code__.co_varnames else {}
w, c = time.perf_counter(), time.process_time()
to_cube(Source("latlong", np.ones((64, 128, 3), np.float32)), 16, **kw)
print(json.dumps({"to_cube": (time.perf_counter() - w, time.process_time() - c)}))
'''


def compile_times(root=None):
    """{kernel: (wall, CPU s)} of the first calls on an empty numba cache; with root, of the
    checkout there (its whole first to_cube call)."""
    cache = tempfile.mkdtemp(prefix="envbake-numba-empty-")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    if root:
        env["PYTHONPATH"] = root
    r = subprocess.run([sys.executable, "-c", BASELINE_COMPILE if root else COMPILE],
                       capture_output=True, text=True, env=env, cwd=tempfile.gettempdir(), check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def level0_times(width, repeats, root=None):
    """(first call, next call) wall and CPU seconds, medians over `repeats` fresh processes,
    of the installed pipeline and, interleaved with it, of the checkout at `root`."""
    runs = {None: [], root: []}
    for _ in range(repeats):
        for where in ([None, root] if root else [None]):
            env = dict(os.environ) if where is None else dict(
                os.environ, PYTHONPATH=where, NUMBA_CACHE_DIR=os.path.join(where, ".numba-cache"))
            r = subprocess.run([sys.executable, "-c", LEVEL0, os.path.join(REPO, "data_synthetic"),
                                str(width)], capture_output=True, text=True, env=env,
                               cwd=tempfile.gettempdir(), check=True)
            runs[where].append(json.loads(r.stdout.strip().splitlines()[-1]))
    return {where: [[statistics.median(run[k][m] for run in got) for m in range(2)] for k in range(2)]
            for where, got in runs.items() if got}


# --------------------------------------------------------------------------- accuracy

MAIN_LEVEL0 = r'''
import sys
import numpy as np
import envbake
np.savez(sys.argv[1], *[envbake.prefilter(envbake.load_environment(p), size=256, levels=1)[0]
                        for p in sys.argv[2:]])
'''


def baseline_level0(root, paths, tmp):
    """Level 0 (256) of each input by the pipeline checked out at `root`."""
    import numpy as np
    target = os.path.join(tmp, "baseline_level0.npz")
    subprocess.run([sys.executable, "-c", MAIN_LEVEL0, target, *paths], check=True, capture_output=True,
                   cwd=tempfile.gettempdir(), env=dict(os.environ, PYTHONPATH=root,
                                                       NUMBA_CACHE_DIR=os.path.join(root, ".numba-cache")))
    data = np.load(target)
    return [data[f"arr_{i}"] for i in range(len(paths))]


def accuracy(hdris, out, tmp, root=None, baseline="main", size=256, texels=1500):
    import numpy as np
    import naive
    import envbake
    from envbake.sphere.resample import BILINEAR, BOX, Source, to_cube
    w = np.array([0.2126, 0.7152, 0.0722])
    from envbake.io.images import write_image
    out("| HDRI | source | reading (rule) | ours vs naive, mean | worst smooth texel | "
        f"box vs bilinear reading, mean | p99 | ours vs {baseline}'s level 0, mean |")
    out("|---|---|---|---:|---:|---:|---:|---:|")
    worst = {}
    sources = {}
    for name, path in sorted(hdris.items()):
        env = envbake.load_environment(path)
        big = os.path.join(tmp, f"{name}_1024.exr")
        write_image(big, upsampled(env.pixels), "float")
        sources[name] = (("512x256", path, env.pixels), ("1024x512", big, upsampled(env.pixels)))
    old = {}
    if root:
        flat = [(name, label, p) for name, rows in sources.items() for label, p, _ in rows]
        for (name, label, _), cube in zip(flat, baseline_level0(root, [p for *_, p in flat], tmp)):
            old[name, label] = cube
    for name, rows in sources.items():
        index = np.random.default_rng(7).choice(6 * size * size, texels, replace=False)
        for label, _, img in rows:
            refs = {how: naive.area_average(img.astype(np.float64), size, index, reading=how)
                    for how in (BOX, BILINEAR)}
            rule = naive.latlong_reading(img, size)
            ref, lo, hi = refs[rule]
            y = ref @ w
            cube = to_cube(Source("latlong", img), size)
            got = cube.reshape(-1, 3)[index].astype(np.float64) @ w
            rel = np.abs(got - y) / np.maximum(y, 0.01 * y.mean())
            changed = ""
            if (name, label) in old:
                a, b = cube.astype(np.float64) @ w, old[name, label].astype(np.float64) @ w
                changed = f"{(np.abs(a - b) / np.maximum(b, 0.01 * b.mean())).mean() * 100:.2f}%"
            smooth = hi <= 1.1 * lo
            y_box, y_lin = refs[BOX][0] @ w, refs[BILINEAR][0] @ w
            apart = np.abs(y_box - y_lin) / np.maximum(y_lin, 0.01 * y_lin.mean())
            key = (label, rule)
            mean, smooth_max = worst.get(key, (0.0, 0.0))
            worst[key] = (max(mean, float(rel.mean())), max(smooth_max, float(rel[smooth].max())))
            out(f"| {name} | {label} | {rule} | {rel.mean() * 100:.3f}% | "
                f"{rel[smooth].max() * 100:.2f}% | {apart.mean() * 100:.2f}% | "
                f"{np.percentile(apart, 99) * 100:.1f}% | {changed} |")
    return worst


# --------------------------------------------------------------------------- huge inputs

WHOLE = r'''
import sys
from envbake.pipeline import inputs
inputs.STRIP_ROWS = 0                       # the whole-image path: read whole, then halved
import envbake
envbake.bake([sys.argv[1]], sys.argv[2])
'''


def same_files(a, b):
    names = sorted(os.listdir(a))
    return names == sorted(os.listdir(b)) and all(
        open(os.path.join(a, n), "rb").read() == open(os.path.join(b, n), "rb").read() for n in names)


# `python -c` puts the working directory first on sys.path, where a checkout's envbake/ would
# shadow the baseline's
BASELINE_BAKE = ("import sys; sys.path = [p for p in sys.path if p not in ('', '.')]; "
                 "import envbake; envbake.bake([sys.argv[1]], sys.argv[2])")

SH_FULL = r'''
import json, sys
import numpy as np
import envbake
from envbake.pipeline.inputs import load_environment
from envbake.lighting.specular import largest_face
full = envbake.sh(load_environment(sys.argv[1])).radiance
worked = envbake.sh(load_environment(sys.argv[1], working_size=largest_face())).radiance
print(json.dumps(float(np.abs(worked - full).max() / np.abs(full).max())))
'''


def huge(widths, root, baseline, tmp, out):
    import run
    exe = run.envbake_exe()
    out(f"| input | ours: wall s | peak RSS MiB | {baseline}: wall s | peak RSS MiB | "
        "strips = whole image |")
    out("|---|---:|---:|---:|---:|---|")
    for width in widths:
        for negatives in (False, True):
            path = huge_input(width, negatives)
            ours = os.path.join(tmp, f"ours{width}")
            wall, _, rss = run.run_process([exe, "bake", path, "-o", ours])
            old = ("", "")
            if root:
                env = dict(os.environ, PYTHONPATH=root, NUMBA_CACHE_DIR=os.path.join(root, ".numba-cache"))
                try:
                    w2, _, r2 = run.run_process([sys.executable, "-c", BASELINE_BAKE, path,
                                                 os.path.join(tmp, "old")], env)
                    old = (f"{w2:.1f}", f"{r2:.0f}")
                except RuntimeError as exc:
                    old = ("failed", str(exc).strip().splitlines()[-1][:60])
            same = ""
            if width <= 8192:
                whole = os.path.join(tmp, f"whole{width}")
                subprocess.run([sys.executable, "-c", WHOLE, path, whole], check=True,
                               capture_output=True, cwd=tempfile.gettempdir())
                same = "yes" if same_files(ours, whole) else "**NO**"
            label = f"{width}x{width // 2}" + (" with negative texels" if negatives else "")
            out(f"| {label} | {wall:.1f} | {rss:.0f} | {old[0]} | {old[1]} | {same} |")
    path = huge_input(8192)
    r = subprocess.run([sys.executable, "-c", SH_FULL, path], capture_output=True, text=True,
                       cwd=tempfile.gettempdir(), check=True)
    out()
    out(f"SH of {os.path.basename(path)} from the 4096-wide working image against the full "
        f"image's: largest coefficient difference {json.loads(r.stdout.splitlines()[-1]):.2e} of "
        "the largest coefficient.")


# --------------------------------------------------------------------------- report

def run(out, quick=False, huge_widths=(4096, 8192, 16384), baseline="main", hdris=None,
        prefilter_baseline=None):
    """Every section above, printed through `out` (run.py's report); prefilter_baseline: a
    commit whose prefilter to time beside ours per level on the HDRIs (run.regression)."""
    import shutil
    import run as bench
    tmp = tempfile.mkdtemp(prefix="envbake-level0-")
    root = bench.pipeline_at(baseline, os.path.join(tmp, "baseline")) if baseline else None
    out("## Level 0 (benchmarks/level0.py)")
    out()
    c = compile_times()
    out("Compile on an empty NUMBA_CACHE_DIR (fresh process, each kernel's first call on a tiny "
        "input, with the kernels it calls; wall / CPU s): "
        + ", ".join(f"`{k}` {w:.2f} / {cpu:.2f}" for k, (w, cpu) in c.items()) + ".")
    if root:
        (w, cpu), = compile_times(root).values()
        out(f"{baseline}'s first to_cube call on an empty cache (its _resample and samplers): "
            f"{w:.2f} / {cpu:.2f} s.")
    out()
    repeats = 1 if quick else 5
    out(f"to_cube of data_synthetic's sky onto a 256 cube, level 0 of the default prefilter "
        f"(fresh process, median of {repeats}, interleaved with {baseline}'s; first call: "
        "weights built and applied; next: applied):")
    out()
    out("| source | pipeline | first call wall s | CPU s | next call wall s | CPU s |")
    out("|---|---|---:|---:|---:|---:|")
    for width in (1024, 512):
        for where, ((fw, fc), (nw, nc)) in level0_times(width, repeats, root).items():
            out(f"| {width}x{width // 2} | {'ours' if where is None else baseline} | {fw:.3f} | "
                f"{fc:.3f} | {nw:.3f} | {nc:.3f} |")
    if not quick:
        hdris = hdris or bench.real_hdris()
        out()
        out(f"Level 0 (256) of the {len(hdris)} photographed HDRIs against tests/naive.py's area "
            "average (1500 texels; naive: 64 x 64 nearest sub-samples a texel for boxes, 8 x 8 "
            "bilinear ones for the interpolant), how far the two readings are apart, and how far "
            f"level 0 moved from {baseline}'s (every texel):")
        out()
        worst = accuracy(hdris, out, tmp, root, baseline)
        out()
        out("Worst over the HDRIs (mean, smooth texel): " + "; ".join(
            f"{label} read as {rule}: {m * 100:.3f}%, {s * 100:.2f}%" for (label, rule), (m, s) in
            sorted(worst.items())) + ".")
    out()
    out("`bake` of generated float EXRs (data_synthetic's sky with a sun; never committed), "
        f"whole process, beside {baseline} in the same run; strips = whole image: the outputs "
        "of the strip reader byte-identical to reading the image whole:")
    out()
    huge(huge_widths, root, baseline, tmp, out)
    if root:
        subprocess.run(["git", "-C", REPO, "worktree", "remove", "--force", root], capture_output=True)
    if prefilter_baseline and not quick:
        out()
        out(f"### prefilter per level beside {prefilter_baseline} (run.regression; **▲**: 20% "
            "slower or less accurate)")
        out()
        totals, _, marked, _ = bench.regression(hdris, prefilter_baseline, tmp, out)
        out()
        out(f"Summed over the HDRIs: {totals[0]:.2f} s, baseline {totals[1]:.2f} s. Marked: "
            + ("; ".join(marked) if marked else "none") + ".")
    shutil.rmtree(tmp, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one run, no HDRI accuracy, up to 8192")
    ap.add_argument("--huge", action="store_true", help="also 32768x16384 (6 GiB of float input)")
    ap.add_argument("--baseline", default="main", help="commit level 0 and the huge bakes compare with")
    ap.add_argument("--prefilter-baseline", default=None,
                    help="also time the prefilter per level beside this commit (run.py's BASELINE: 845c43f)")
    ap.add_argument("--output", default=os.path.join(HERE, "level0_results.md"))
    args = ap.parse_args()
    widths = (4096, 8192) if args.quick else (4096, 8192, 16384) + ((32768,) if args.huge else ())
    lines = []

    def out(s=""):
        print(s, flush=True)
        lines.append(s)
    run(out, args.quick, widths, args.baseline, prefilter_baseline=args.prefilter_baseline)
    with open(args.output, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
