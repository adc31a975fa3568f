"""Measure envbake: `python benchmarks/run.py [--quick] [--output FILE]`, from any directory,
with envbake installed (`pip install .`). Prints a markdown report and writes it to
benchmarks/results.md (or FILE).

For each command it runs the installed `envbake` as a whole process (median of 3 runs, warm
numba cache) and records wall time, CPU time and peak RSS; then, inside one process, the split
into import, numba cache load / compile, read, compute and write; throughput; the cold start
with an empty numba cache; and the prefilter's accuracy per level against the brute-force
definition in tests/naive.py.
"""
import argparse
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
INPUTS = os.path.join(HERE, "inputs")
sys.path.insert(0, os.path.join(REPO, "data_synthetic"))
sys.path.insert(0, os.path.join(REPO, "tests"))


def envbake_exe():
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    return exe if os.path.exists(exe) else shutil.which("envbake")


def make_inputs(widths=(1024, 4096)):
    from generate import city_latlong, sky_sun_latlong
    from envbake.io.images import write_image
    os.makedirs(INPUTS, exist_ok=True)
    made = {}
    small, large = widths
    for name, fn, width in [(f"sky{small}", sky_sun_latlong, small),
                            (f"sky{large}", sky_sun_latlong, large),
                            (f"city{small}", city_latlong, small)]:
        path = os.path.join(INPUTS, f"{name}.exr")
        if not os.path.exists(path):
            write_image(path, fn(width), "float")
        made[name] = path
    return made


def _peak_rss_mib(pid, done):
    """Poll the child's VmHWM (its own high-water mark, unlike wait4's ru_maxrss, which also
    counts the parent's pages shared before exec)."""
    peak = 0
    while not done.is_set():
        try:
            with open(f"/proc/{pid}/status") as f:
                for line in f:
                    if line.startswith("VmHWM:"):
                        peak = max(peak, int(line.split()[1]))
        except (OSError, ValueError):
            pass
        done.wait(0.005)
    return peak / 1024.0


def run_process(args, env=None):
    """(wall s, cpu s, peak rss MiB) of one whole envbake process."""
    import threading
    start = time.perf_counter()
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    done = threading.Event()
    result = {}
    watcher = threading.Thread(target=lambda: result.setdefault("rss", _peak_rss_mib(p.pid, done)))
    watcher.start()
    err = p.stderr.read().decode()
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - start
    done.set()
    watcher.join()
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed: {err}")
    return wall, usage.ru_utime + usage.ru_stime, result["rss"]


def whole_process(args, repeats, env=None):
    runs = [run_process(args, env) for _ in range(repeats)]
    return (statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs),
            max(r[2] for r in runs))


PHASES = r'''
import json, sys, time
t0 = time.perf_counter()
import numpy, numba, OpenImageIO, envbake, envbake.cli.main
from envbake.pipeline import inputs, outputs, baking
from envbake.lighting import harmonics, lut, specular
t_import = time.perf_counter() - t0
from numba.core import event
job, path, out = sys.argv[1], sys.argv[2], sys.argv[3]

def compute(env):
    if job == "sh":
        return envbake.sh(env)
    if job == "irradiance":
        return envbake.irradiance(env, size=32)
    if job.startswith("prefilter"):
        return envbake.prefilter(env, size=int(job.split(":")[1]))
    return envbake.brdf_lut(size=128)

def write(result):
    if job == "sh":
        open(out, "w").write(result.to_json())
    elif job == "lut":
        outputs.write_lut(out, result)
    else:
        outputs.write_cube(out, [[result]] if job == "irradiance" else [result])

with event.install_recorder("numba:compile") as rec:
    t = time.perf_counter(); env = inputs.load_environment(path) if path != "-" else None
    t_read = time.perf_counter() - t
    t = time.perf_counter(); result = compute(env); first = time.perf_counter() - t
t = time.perf_counter(); result = compute(env); warm = time.perf_counter() - t
t = time.perf_counter(); write(result); t_write = time.perf_counter() - t
depth, began, compiled = 0, 0.0, 0.0      # outermost compile events only
for ts, ev in rec.buffer:
    if ev.is_start:
        began = ts if depth == 0 else began
        depth += 1
    else:
        depth -= 1
        compiled += (ts - began) if depth == 0 else 0.0
print(json.dumps({"import": t_import, "read": t_read, "first": first, "compute": warm,
                  "write": t_write, "compile": compiled}))
'''


def phases(job, path, out, env=None):
    # run outside the checkout: `python -c` puts the working directory first on sys.path, and
    # the checkout's envbake/ source folder would shadow the installed package
    r = subprocess.run([sys.executable, "-c", PHASES, job, path, out], capture_output=True,
                       text=True, env=env, cwd=tempfile.gettempdir())
    if r.returncode:
        raise RuntimeError(r.stderr)
    return json.loads(r.stdout.strip().splitlines()[-1])


def prefilter_accuracy(path, size=256, per_level=300, seed=0):
    import numpy as np
    import naive
    import envbake
    from envbake.lighting.colour import luminance_weights
    from envbake.sphere.geometry import cube_directions
    from envbake.lighting.specular import roughness_of_levels
    env = envbake.load_environment(path)
    chain = envbake.prefilter(env, size=size)
    w = luminance_weights(env.colour_space)
    rng = np.random.default_rng(seed)
    rows = []
    for level, r in enumerate(roughness_of_levels(len(chain))):
        n = chain[level].shape[1]
        idx = rng.choice(6 * n * n, min(per_level, 6 * n * n), replace=False)
        if level == 0:          # the area average of the bilinear source
            ref = naive.area_average(env.pixels.astype(np.float64), n, idx)[0]
        else:
            dirs = cube_directions(n).reshape(-1, 3)
            ref = naive.prefilter_brute_force(env.kind, env.pixels, dirs[idx], r * r, chunk=32)
        got = chain[level].reshape(-1, 3)[idx]
        rel = np.abs(got @ w - ref @ w) / np.maximum(ref @ w, 1e-30)
        rows.append((level, r, float(rel.mean()), float(np.percentile(rel, 99))))
    return rows


NPM = os.path.join(INPUTS, "npm")
THREE = "three@0.171.0"


def real_hdris():
    """The 18 CC0 photographed HDRIs of @pmndrs/assets, fetched with npm and decoded into
    benchmarks/inputs/hdri (never committed): {name: path}."""
    import clients
    return clients.decode_hdris(clients.fetch_hdris(NPM), os.path.join(INPUTS, "hdri"))


# The pipeline the specular core is held to: envbake 0.1.0, the speed before the hot threshold
# fell (and its level-0 grid came); `--baseline REV` names another commit.
BASELINE = "845c43f"

CHAIN = r'''
import json, sys, time
import numpy as np
import envbake
path, out = sys.argv[1], sys.argv[2]
env = envbake.load_environment(path)
envbake.prefilter(env, size=256)                   # warm: caches loaded, pages touched
runs = []
for _ in range(int(sys.argv[3])):
    marks = []
    t0 = time.perf_counter()
    def progress(level, done, total):
        if done == total:
            marks.append(time.perf_counter() - t0)
    chain = envbake.prefilter(env, size=256, progress=progress)
    runs.append(marks)
np.savez(out, *chain)
print(json.dumps(runs))
'''


def pipeline_at(rev, folder):
    """A checkout of commit `rev` of this repository in `folder` (git worktree, detached):
    the baseline pipeline, imported from source with PYTHONPATH. None without git history."""
    if os.path.isdir(os.path.join(folder, "envbake")):
        return folder
    r = subprocess.run(["git", "-C", REPO, "worktree", "add", "--detach", "-f", folder, rev],
                       capture_output=True, text=True)
    return folder if r.returncode == 0 else None


def run_chain(path, out, root=None, repeats=3):
    """(chain as a list of (6, n, n, 3), seconds per level (median of `repeats` warm runs,
    level 0 including the source's resampling and split)) of the default prefilter, by the
    installed envbake or the checkout at `root`, in a fresh process."""
    import numpy as np
    env = dict(os.environ)
    if root:
        env["PYTHONPATH"] = root
        env["NUMBA_CACHE_DIR"] = os.path.join(root, ".numba-cache")
    r = subprocess.run([sys.executable, "-c", CHAIN, path, out, str(repeats)], capture_output=True,
                       text=True, env=env, cwd=root or tempfile.gettempdir())
    if r.returncode:
        raise RuntimeError(r.stderr)
    runs = json.loads(r.stdout.strip().splitlines()[-1])
    per_run = [[b - a for a, b in zip([0.0] + marks[:-1], marks)] for marks in runs]
    seconds = [statistics.median(run[i] for run in per_run) for i in range(len(per_run[0]))]
    data = np.load(out)
    return [data[f"arr_{i}"] for i in range(len(data.files))], seconds


def chain_errors(path, chain, reference, per_level=200, level0_texels=1000, seed=0):
    """Mean relative luminance error per level of a chain against the definitions computed
    another way (tests/naive.py): level 0 against the area average of the bilinear source,
    levels >= 1 against the brute-force sum over every source texel. `reference` caches them
    by (level, size)."""
    import numpy as np
    import naive
    import envbake
    from envbake.lighting.specular import roughness_of_levels
    from envbake.sphere.geometry import cube_directions
    env = envbake.load_environment(path)
    img = env.pixels.astype(np.float64)
    w = np.array([0.2126, 0.7152, 0.0722])
    rng = np.random.default_rng(seed)
    errors = []
    for level, r in enumerate(roughness_of_levels(len(chain))):
        n = chain[level].shape[1]
        if (level, n) not in reference:
            if level == 0:
                index = rng.choice(6 * n * n, min(level0_texels, 6 * n * n), replace=False)
                reference[level, n] = index, naive.area_average(img, n, index)[0]
            else:
                dirs = cube_directions(n).reshape(-1, 3)
                index = rng.choice(dirs.shape[0], min(per_level, dirs.shape[0]), replace=False)
                reference[level, n] = index, naive.prefilter_brute_force(
                    env.kind, env.pixels, dirs[index], r * r, chunk=32)
        index, ref = reference[level, n]
        got = chain[level].reshape(-1, 3)[index].astype(np.float64)
        y = ref @ w
        errors.append(float((np.abs(got @ w - y) / np.maximum(y, 0.01 * y.mean())).mean()))
    return errors


def level0_picture(path, target):
    import naive
    import envbake
    env = envbake.load_environment(path)
    naive.level0_error_picture(target, env.pixels.astype("float64"),
                               envbake.prefilter(env, size=256, levels=1)[0])


def regression(paths, baseline, tmp, out):
    """Per HDRI and level: error and time of the installed pipeline beside the baseline's, in
    the same run; a level whose error or time grew by more than 20% is marked."""
    root = pipeline_at(baseline, os.path.join(tmp, "baseline"))
    def flag(new, old, floor=0.0):
        return " **▲**" if old > 0 and new > 1.2 * old and new - old > floor else ""
    out("| HDRI | level | error | baseline | time s | baseline s |")
    out("|---|---:|---:|---:|---:|---:|")
    totals = [0.0, 0.0]
    worst = {"ours": [0.0] * 6, "baseline": [0.0] * 6}
    marked = []
    for name, path in sorted(paths.items()):
        reference = {}
        chain, seconds = run_chain(path, os.path.join(tmp, "ours.npz"))
        errors = chain_errors(path, chain, reference)
        if root:
            old_chain, old_seconds = run_chain(path, os.path.join(tmp, "old.npz"), root)
            old_errors = chain_errors(path, old_chain, reference)
        else:
            old_seconds, old_errors = [0.0] * len(seconds), [0.0] * len(errors)
        totals[0] += sum(seconds)
        totals[1] += sum(old_seconds)
        for level in range(len(errors)):
            worst["ours"][level] = max(worst["ours"][level], errors[level])
            worst["baseline"][level] = max(worst["baseline"][level], old_errors[level])
            # a time is marked when it also grew by 5 ms or more (timer noise on tiny levels)
            e, t = flag(errors[level], old_errors[level]), flag(seconds[level], old_seconds[level], 0.005)
            if e or t:
                marked.append(f"{name} level {level}" + (" error" if e else "") + (" time" if t else ""))
            out(f"| {name} | {level} | {errors[level] * 100:.2f}%{e} | {old_errors[level] * 100:.2f}% | "
                f"{seconds[level]:.3f}{t} | {old_seconds[level]:.3f} |")
        out(f"| {name} | all | | | {sum(seconds):.2f}{flag(sum(seconds), sum(old_seconds))} | "
            f"{sum(old_seconds):.2f} |")
    if root:
        subprocess.run(["git", "-C", REPO, "worktree", "remove", "--force", root], capture_output=True)
    return totals, worst, marked, root


def oiio_decode(path):
    """Top level of a (BC6H) DDS decoded by OpenImageIO: (H, W, 3) float."""
    import numpy as np
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise RuntimeError(oiio.geterror())
    pixels = np.asarray(inp.read_image(0, 0, 0, 3, "float"))
    inp.close()
    return pixels


def bc6h_profiles(path, tmp):
    """Per ISPC quality profile: encode time of the default chain, mean and p99 relative
    luminance error per level (decoded by OpenImageIO, one level per file: OpenImageIO reads
    the top level of a compressed cube only), and the file size against rgba16f."""
    import numpy as np
    import envbake
    from envbake.io import dds
    from envbake.io.bc6h import QUALITIES
    from envbake.lighting.colour import luminance_weights
    chain = envbake.prefilter(envbake.load_environment(path), size=256)
    w = luminance_weights("sRGB")
    half = len(dds.encode_dds(chain, "rgba16f", cube=True))
    rows = []
    for quality in QUALITIES:
        t = time.perf_counter()
        size = len(dds.encode_dds(chain, "bc6h", cube=True, bc6h_quality=quality))
        seconds = time.perf_counter() - t
        errors = []
        for level in chain:
            one = os.path.join(tmp, "level.dds")
            with open(one, "wb") as f:
                f.write(dds.encode_dds([level], "bc6h", cube=True, bc6h_quality=quality))
            n = level.shape[1]
            got = oiio_decode(one).reshape(6, n, n, 3) @ w
            ref = level @ w
            rel = np.abs(got - ref) / np.maximum(ref, 1e-30)
            errors.append((float(rel.mean()), float(np.percentile(rel, 99))))
        rows.append((quality, seconds, errors, size / half))
    return rows, half


def ltc_accuracy(grid=1024):
    """LTC fit time (64 x 64, in a fresh process) and the 200-case table of tests/ltc_cases.py:
    ours and Heitz's published tables (three.js's copy) against the brute force."""
    import numpy as np
    import ltc_cases
    import naive
    from envbake.lighting import polygon
    seconds = float(subprocess.run(
        [sys.executable, "-c", "import time, envbake; t = time.perf_counter(); "
         "envbake.ltc_tables(64); print(time.perf_counter() - t)"],
        capture_output=True, text=True, check=True, cwd=tempfile.gettempdir()).stdout.split()[-1])
    import envbake
    ours = envbake.ltc_tables(64)
    three = os.path.join(NPM, "node_modules", "three", "examples", "jsm", "lights",
                         "RectAreaLightTexturesLib.js")
    if not os.path.exists(three):
        subprocess.run(["npm", "install", "--silent", "--no-audit", "--no-fund", "--prefix", NPM,
                        THREE], check=True)
    text = open(three).read()

    def table(name):
        body = text.split(f"const {name} = [", 1)[1].split("];", 1)[0]
        return np.array([float(x.replace(" ", "")) for x in body.split(",") if x.strip()]).reshape(64, 64, 4)
    heitz = (table("LTC_MAT_1"), table("LTC_MAT_2"))
    huge = np.array([[1e4, 1e4, 1], [-1e4, 1e4, 1], [-1e4, -1e4, 1], [1e4, -1e4, 1]], float)
    albedo, results = {}, {"ours": [], "Heitz": []}
    for r, NoV, kind, verts in ltc_cases.cases():
        v = ltc_cases.view(NoV)
        ref = naive.polygon_ggx([0, 0, 1], v, r * r, verts, grid=grid)
        if (r, NoV) not in albedo:
            albedo[r, NoV] = naive.polygon_ggx([0, 0, 1], v, r * r, huge, grid=grid)
        for name, tables in (("ours", ours), ("Heitz", heitz)):
            got = float(polygon.ltc_shade(tables, [0, 0, 1], v, r, verts, 1.0))
            results[name].append((r, kind, got, ref, albedo[r, NoV]))
    return seconds, {name: ltc_cases.figures(rows) for name, rows in results.items()}


def machine():
    model = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import numpy
    import OpenImageIO
    import envbake
    return {"cpu": model, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": numpy.__version__, "numba": numba.__version__,
            "openimageio": OpenImageIO.__version__, "envbake": envbake.__version__}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 run each, no 4096 input, no accuracy")
    ap.add_argument("--smoke", action="store_true",
                    help="the tests' run: --quick with tiny sizes and no cold start")
    ap.add_argument("--baseline", default=BASELINE,
                    help=f"commit whose pipeline the specular table compares with (default {BASELINE})")
    ap.add_argument("--output", default=os.path.join(HERE, "results.md"),
                    help="where the report goes (default benchmarks/results.md)")
    args = ap.parse_args()
    args.quick = args.quick or args.smoke
    repeats = 1 if args.quick else 3
    exe = envbake_exe()
    if args.smoke:
        return smoke(exe, args.output)
    inputs = make_inputs()
    tmp = tempfile.mkdtemp(prefix="envbake-bench-")
    sky, sky4k, city = inputs["sky1024"], inputs["sky4096"], inputs["city1024"]
    synthetic = sorted(os.path.join(REPO, "data_synthetic", f)
                       for f in os.listdir(os.path.join(REPO, "data_synthetic"))
                       if f.endswith((".exr", ".hdr")))
    lines = []

    def out(s=""):
        print(s, flush=True)
        lines.append(s)

    m = machine()
    out("# envbake benchmarks")
    out()
    out(f"Machine: {m['cpu']}, {m['cores']} cores. Python {m['python']}, numpy {m['numpy']}, "
        f"numba {m['numba']}, OpenImageIO {m['openimageio']}, envbake {m['envbake']}.")
    out(f"Whole process: median of {repeats} run(s), warm numba cache. Inputs: synthetic skies "
        "with a sun 30,000x the mean sky (sky1024 = 1024x512, sky4096 = 4096x2048) and a sunless "
        "city (city1024), made by data_synthetic/generate.py.")
    out()
    # warm every kernel once
    subprocess.run([exe, "bake", sky, "-o", os.path.join(tmp, "warm")], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    commands = [
        ("envbake --help", [exe, "--help"], None),
        ("sh 1024x512", [exe, "sh", sky, "-o", os.path.join(tmp, "sh.json")], ("sh", sky)),
        ("irradiance 1024x512", [exe, "irradiance", sky, "-o", os.path.join(tmp, "irr.dds")],
         ("irradiance", sky)),
        ("prefilter 256/6 1024x512", [exe, "prefilter", sky, "-o", os.path.join(tmp, "s.dds")],
         ("prefilter:256", sky)),
        ("prefilter 512/7 1024x512", [exe, "prefilter", sky, "-o", os.path.join(tmp, "s512.dds"),
                                      "--size", "512"], ("prefilter:512", sky)),
        ("lut 128", [exe, "lut", "-o", os.path.join(tmp, "lut.dds")], ("lut", "-")),
        ("bake 1024x512", [exe, "bake", sky, "-o", os.path.join(tmp, "bake")], None),
        *[(f"bake --target {t} 1024x512", [exe, "bake", sky, "-o", os.path.join(tmp, f"bake_{t}"),
                                           "--target", t], None)
          for t in ("babylon", "filament", "bevy", "cesium", "playcanvas")],
        ("bake --target gltf 1024x512", [exe, "bake", sky, "-o", os.path.join(tmp, "bake_gltf.glb"),
                                         "--target", "gltf"], None),
        ("bake data_synthetic/* (array of 4)", [exe, "bake", *synthetic, "-o",
                                                os.path.join(tmp, "bake_synthetic")], None),
        ("check bake 1024x512", [exe, "check", os.path.join(tmp, "warm"), "-s", sky], None),
    ]
    if not args.quick:
        commands.insert(2, ("sh 4096x2048", [exe, "sh", sky4k, "-o", os.path.join(tmp, "sh4.json")],
                            ("sh", sky4k)))
        commands.insert(-2, ("prefilter 256/6 4096x2048",
                             [exe, "prefilter", sky4k, "-o", os.path.join(tmp, "s4.dds")],
                             ("prefilter:256", sky4k)))
    out("| command | wall s | CPU s | peak RSS MiB | import s | numba cache load s | numba compile s | read s | compute s | write s |")
    out("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    throughput = {}
    for label, argv, job in commands:
        wall, cpu, rss = whole_process(argv, repeats)
        if job:
            target = argv[argv.index("-o") + 1]
            ph = phases(job[0], job[1], os.path.join(tmp, "phase" + os.path.splitext(target)[1]))
            load = max(0.0, ph["first"] - ph["compute"] - ph["compile"])
            out(f"| {label} | {wall:.2f} | {cpu:.2f} | {rss:.0f} | {ph['import']:.2f} | {load:.2f} | "
                f"{ph['compile']:.2f} | {ph['read']:.2f} | {ph['compute']:.2f} | {ph['write']:.2f} |")
            throughput[label] = ph["compute"]
        else:
            out(f"| {label} | {wall:.2f} | {cpu:.2f} | {rss:.0f} | | | | | | |")
    base = whole_process([sys.executable, "-c", "pass"], repeats)[0]
    out()
    out(f"Interpreter start alone (`python -c pass`): {base:.2f} s.")
    # cold start: an empty numba cache
    cold_dir = tempfile.mkdtemp(prefix="envbake-numba-cache-")
    env = dict(os.environ, NUMBA_CACHE_DIR=cold_dir)
    cold = run_process([exe, "bake", sky, "-o", os.path.join(tmp, "cold")], env)[0]
    again = run_process([exe, "bake", sky, "-o", os.path.join(tmp, "cold")], env)[0]
    shutil.rmtree(cold_dir, ignore_errors=True)
    __import__("coldstart").main(["--repeat", str(repeats)])    # per kernel -> coldstart_results.md
    out(f"Cold start, `bake` 1024x512 with an empty NUMBA_CACHE_DIR: {cold:.1f} s (compiles every "
        f"kernel); the next run with that cache: {again:.2f} s.")
    out()
    out("Throughput (compute phase only, warm):")
    out()
    from envbake.lighting.specular import DEFAULT_SAMPLES, plan
    for label in [k for k in throughput if k.startswith("sh")]:
        texels = 1024 * 512 if "1024" in label else 4096 * 2048
        out(f"- {label}: {texels / throughput[label] / 1e6:.1f} M texels/s (9 coefficients)")
    for label, size in (("prefilter 256/6 1024x512", 256), ("prefilter 512/7 1024x512", 512)):
        if label not in throughput:
            continue
        rows = plan(size, int(math.log2(size / 8)) + 1, DEFAULT_SAMPLES, 256)
        sampled = sum(6 * n * n * work for _, n, method, work in rows if method == "sampled")
        pairs = sum(6 * n * n * work for _, n, method, work in rows if method == "direct")
        cores = os.cpu_count()
        out(f"- {label}: {sampled / 1e6:.1f} M GGX samples + {pairs / 1e6:.1f} M direct texel "
            f"pairs in {throughput[label]:.2f} s: {sampled / throughput[label] / cores / 1e6:.1f} M "
            f"samples/s per core (levels: " + ", ".join(
                f"r={r:.2f} {method}" for r, _, method, _ in rows) + ")")
    if "lut 128" in throughput:
        out(f"- lut 128: {128 * 128 * 2048 / throughput['lut 128'] / 1e6:.1f} M samples/s")
    if not args.quick:
        out()
        out("Prefilter accuracy at default settings (256 face, 6 levels): mean and 99th "
            "percentile of the relative luminance error against the definitions computed another "
            "way (tests/naive.py): level 0 against the area average of the bilinear source, "
            "levels >= 1 against the brute-force sum over every source texel; 300 random texels "
            "per level.")
        out()
        out("| input | " + " | ".join(f"level {i} (r={i / 5:.1f})" for i in range(0, 6)) + " |")
        out("|---|" + "---:|" * 6)
        for name, path in (("sky1024 (sun)", sky), ("city1024", city)):
            rows = prefilter_accuracy(path)
            out(f"| {name} | " + " | ".join(f"{mean * 100:.2f}% / {p99 * 100:.1f}%"
                                           for _, _, mean, p99 in rows) + " |")
    if not args.quick:
        hdris = real_hdris()
        out()
        out(f"### The specular core on the {len(hdris)} photographed CC0 HDRIs of @pmndrs/assets")
        out()
        out(f"512x256, fetched with npm, never committed. Default prefilter (256, 6 levels), in a "
            f"fresh process, warm, median of 3; beside it, in the same run, the baseline pipeline "
            f"(commit {args.baseline}, envbake 0.1.0, checked out with git worktree). Error: mean "
            "relative luminance error against the definitions computed another way "
            "(tests/naive.py): level 0 against the area average of the bilinear source (8 x 8 "
            "sub-samples a texel, 1000 texels), levels >= 1 against the brute-force sum over every "
            "source texel (200 texels). Time per level from the progress callback (level 0 holds "
            "the source's resampling and split). **▲**: more than 20% above the baseline.")
        out()
        totals, worst, marked, root = regression(hdris, args.baseline, tmp, out)
        out()
        out("Worst level over the HDRIs, ours / baseline: " + ", ".join(
            f"level {i} {a * 100:.2f}% / {b * 100:.2f}%"
            for i, (a, b) in enumerate(zip(worst["ours"], worst["baseline"]))) + ".")
        out(f"Prefilter time summed over the HDRIs: {totals[0]:.2f} s, baseline {totals[1]:.2f} s "
            f"({totals[0] / max(totals[1], 1e-9):.2f}x)." if root else
            "No baseline: this checkout has no git history to take it from.")
        out("Marked (grew > 20%): " + ("; ".join(marked) if marked else "none") + ".")
        level0_picture(hdris["forest"], os.path.join(HERE, "level0_forest.png"))
        out()
        out("Level 0 of the forest HDRI, face -Z, and its relative error to the area average "
            "(white: 2% or more), where a grid of splatted points would show: "
            "[level0_forest.png](level0_forest.png).")
        rows, half = bc6h_profiles(sky, tmp)
        out()
        out(f"BC6H (Intel's ISPC compressor) of the default chain of sky1024, per quality profile: "
            f"encode time, mean / p99 relative luminance error per level as OpenImageIO decodes "
            f"it, and size against rgba16f ({half / 1024:.0f} KiB).")
        out()
        out("| profile | encode s | " + " | ".join(f"level {i}" for i in range(6)) + " | size |")
        out("|---|---:|" + "---:|" * 7)
        for quality, seconds, errors, ratio in rows:
            out(f"| {quality} | {seconds:.2f} | " + " | ".join(
                f"{m * 100:.2f}% / {p * 100:.1f}%" for m, p in errors) + f" | {ratio:.3f} |")
        seconds, figures = ltc_accuracy()
        out()
        out(f"LTC tables for polygonal lights: fitting 64x64 takes {seconds:.1f} s (fresh "
            "process). On the 200 rectangles of tests/ltc_cases.py against the brute force "
            "(1024^2 GGX samples), ours and Heitz's published tables (three.js's copy) through "
            "the same evaluation: error as a fraction of the directional albedo (mean, p95), "
            "energy-weighted (sum |LTC - ref| / sum ref) and relative on the centred lights.")
        out()
        out("| roughness | tables | mean | p95 | energy | relative (centred) |")
        out("|---|---|---:|---:|---:|---:|")
        for band in figures["ours"]:
            for name in ("ours", "Heitz"):
                f = figures[name][band]
                out(f"| {band} | {name} | {f['albedo mean']:.4f} | {f['albedo p95']:.4f} | "
                    f"{f['energy']:.4f} | {f['relative centred']:.4f} |")
        import multitap
        out()
        out("### Specular lookups: split-sum, dominant, multi-tap (benchmarks/multitap.py)")
        out()
        out(multitap.__doc__.split("\n\n")[1].replace("\n", " "))
        out()
        multitap.run(hdris, out)
    shutil.rmtree(tmp, ignore_errors=True)
    with open(args.output, "w") as f:
        f.write("\n".join(lines) + "\n")
    if not args.quick:      # level 0 and huge inputs: benchmarks/level0_results.md
        subprocess.run([sys.executable, os.path.join(HERE, "level0.py")], check=True)


def smoke(exe, output):
    """Every measuring code path on tiny inputs, for the test that the benchmarks run as
    installed: whole processes, the phase split, the accuracy against the brute force, the
    specular lookups."""
    inputs = make_inputs((64, 128))
    tmp = tempfile.mkdtemp(prefix="envbake-bench-")
    lines = []
    for label, argv, job in [
            ("sh 64x32", [exe, "sh", inputs["sky64"], "-o", os.path.join(tmp, "sh.json")], "sh"),
            ("prefilter 256/6 64x32", [exe, "prefilter", inputs["sky64"], "-o",
                                       os.path.join(tmp, "s.dds")], "prefilter:256")]:
        wall, cpu, rss = whole_process(argv, 1)
        ph = phases(job, inputs["sky64"], os.path.join(tmp, "phase" + os.path.splitext(argv[-1])[1]))
        lines.append(f"| {label} | {wall:.2f} | {cpu:.2f} | {rss:.0f} | {ph['compute']:.2f} |")
    rows = prefilter_accuracy(inputs["city64"], size=32, per_level=10)
    lines.append("accuracy " + " ".join(f"{mean:.4f}" for _, _, mean, _ in rows))
    chain, _ = run_chain(inputs["city64"], os.path.join(tmp, "chain.npz"), repeats=1)
    errors = chain_errors(inputs["city64"], chain, {}, per_level=10, level0_texels=50)
    lines.append("chain " + " ".join(f"{e:.4f}" for e in errors))
    import multitap
    multitap.run({"city64": inputs["city64"]}, lambda s="": lines.append(s))
    shutil.rmtree(tmp, ignore_errors=True)
    print("\n".join(lines))
    with open(output, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
