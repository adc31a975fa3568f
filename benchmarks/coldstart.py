"""The first run: envbake's commands on an empty numba cache, and after `envbake warmup`.

    python benchmarks/coldstart.py [--repeat N] [--baseline PYTHON] [--output FILE]

Each command runs as a whole process with NUMBA_CACHE_DIR pointing at a new empty folder (what a
fresh venv, a CI job or a Docker build meets), then again with the cache that run filled. The
process records numba's own compile events and every call into a kernel from Python, so the
report lists, per command, each kernel that compiled (wall and CPU seconds of its outermost
compile, its callees included), its calls and its run time, whatever kernels the code holds
today. Then `envbake warmup` on an empty cache, and each command after it, which must compile
nothing. --baseline runs the same commands with another interpreter's envbake (e.g. a venv of
the previous release) in the same run, side by side. Results go to benchmarks/coldstart_results.md.

The machine's cores may be shared: the CPU seconds are the steadier figure; each cold run is
repeated (--repeat) and the median shown with the range.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

# Runs `envbake ARGS` in this process after hooking numba: its compile events (outermost only,
# wall and thread CPU) and the calls into dispatchers from Python (wall intervals).
CHILD = r'''
import json, os, sys, time
import numba._dispatcher
import numba.core.dispatcher
from numba.core import event

report, args = sys.argv[1], sys.argv[2:]
compiles, calls, stack = [], {}, []

def name(dispatcher):
    f = dispatcher.py_func
    return f"{f.__module__.removeprefix('envbake.')}.{f.__qualname__}"

class Compiles(event.Listener):
    def on_start(self, ev):
        stack.append((time.perf_counter(), time.thread_time()))

    def on_end(self, ev):
        t0, c0 = stack.pop()
        if not stack:
            compiles.append((name(ev.data["dispatcher"]), time.perf_counter() - t0,
                             time.thread_time() - c0))

event.register("numba:compile", Compiles())
call = numba._dispatcher.Dispatcher.__call__

def timed(self, *a, **k):
    t0 = time.perf_counter()
    try:
        return call(self, *a, **k)
    finally:
        calls.setdefault(name(self), []).append((t0, time.perf_counter()))

numba.core.dispatcher.Dispatcher.__call__ = timed
from envbake.cli.main import cli
try:
    cli.main(args=args, prog_name="envbake")
    code = 0
except SystemExit as exc:
    code = exc.code or 0

def union(spans):
    total, end = 0.0, -1.0
    for a, b in sorted(spans):
        if b > end:
            total += b - max(a, end)
            end = b
    return total

with open(report, "w") as f:
    json.dump({"code": code, "compiles": compiles,
               "calls": {k: [len(v), union(v)] for k, v in calls.items()}}, f)
sys.stdout.flush()
sys.stderr.flush()
os._exit(0)
'''


def run(python, args, cache, tmp):
    """(wall s, CPU s, child report) of one envbake process on numba cache folder `cache`."""
    from run import run_process
    report, child = os.path.join(tmp, "report.json"), os.path.join(tmp, "child.py")
    if not os.path.exists(child):
        with open(child, "w") as f:    # a file, not -c: the working directory (a checkout's
            f.write(CHILD)              # envbake/ folder) stays off sys.path
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    wall, cpu, _ = run_process([python, child, report, *args], env)
    with open(report) as f:
        data = json.load(f)
    if data["code"]:
        raise RuntimeError(f"envbake {' '.join(args)} exited {data['code']}")
    return wall, cpu, data


def commands(tmp):
    from run import make_inputs
    sky = make_inputs()["sky1024"]
    return [("bake 1024x512", ["bake", sky, "-o", os.path.join(tmp, "bake")]),
            ("sh 1024x512", ["sh", sky, "-o", os.path.join(tmp, "sh.json")]),
            ("irradiance 1024x512", ["irradiance", sky, "-o", os.path.join(tmp, "irr.dds")]),
            ("prefilter 256 1024x512", ["prefilter", sky, "-o", os.path.join(tmp, "spec.dds")]),
            ("lut 128", ["lut", "-o", os.path.join(tmp, "lut.dds")])]


def measure(python, repeat, tmp, only=None, warmup=True):
    """{command: {"cold": [(wall, cpu, report)], "warm": [...]}}, the warmup's runs and the
    commands' after it; `only`: the commands whose label starts with one of these words."""
    results = {}
    chosen = [(label, args) for label, args in commands(tmp)
              if not only or label.split()[0] in only]
    for label, args in chosen:
        cold, warm = [], []
        for _ in range(repeat):
            cache = tempfile.mkdtemp(prefix="numba-cache-", dir=tmp)
            cold.append(run(python, args, cache, tmp))
            warm.append(run(python, args, cache, tmp))
            shutil.rmtree(cache, ignore_errors=True)
        results[label] = {"cold": cold, "warm": warm}
    warmups, after = [], {}
    if warmup and has_warmup(python):
        for _ in range(repeat):
            cache = tempfile.mkdtemp(prefix="numba-cache-", dir=tmp)
            warmups.append(run(python, ["warmup"], cache, tmp))
            for label, args in chosen:
                after.setdefault(label, []).append(run(python, args, cache, tmp))
            shutil.rmtree(cache, ignore_errors=True)
    return results, warmups, after


def has_warmup(python):
    r = subprocess.run([python, "-m", "envbake.cli.main", "warmup", "--help"],
                       capture_output=True, cwd=tempfile.gettempdir())
    return r.returncode == 0


def median_range(values, fmt="{:.2f}"):
    values = list(values)
    m = statistics.median(values)
    if len(values) == 1:
        return fmt.format(m)
    return f"{fmt.format(m)} ({fmt.format(min(values))}–{fmt.format(max(values))})"


def compiled(report):
    return sum(w for _, w, _ in report["compiles"]), sum(c for _, _, c in report["compiles"])


def kernel_rows(runs):
    """Per kernel over repeated cold runs: (name, compile wall, compile CPU, calls, run wall)."""
    names = []
    for _, _, report in runs:
        names += [n for n, _, _ in report["compiles"] if n not in names]
        names += [n for n in report["calls"] if n not in names]
    rows = []
    for n in names:
        walls, cpus, runs_s, count = [], [], [], 0
        for _, _, report in runs:
            w = sum(x[1] for x in report["compiles"] if x[0] == n)
            c = sum(x[2] for x in report["compiles"] if x[0] == n)
            calls, spent = report["calls"].get(n, (0, 0.0))
            walls.append(w)
            cpus.append(c)
            runs_s.append(max(0.0, spent - w))
            count = calls
        rows.append((n, statistics.median(walls), statistics.median(cpus), count,
                     statistics.median(runs_s)))
    return sorted(rows, key=lambda r: -r[2])


def report(label, python, results, warmups, after, out):
    out(f"### {label} (`{python}`)")
    out()
    out("| command | cold wall s | cold CPU s | compile wall s | compile CPU s | warm wall s | warm CPU s |"
        + (" after warmup: wall s | kernels compiled |" if after else ""))
    out("|---|---:|---:|---:|---:|---:|---:|" + ("---:|---:|" if after else ""))
    for name, r in results.items():
        line = (f"| {name} | {median_range(x[0] for x in r['cold'])} | "
                f"{median_range(x[1] for x in r['cold'])} | "
                f"{median_range(compiled(x[2])[0] for x in r['cold'])} | "
                f"{median_range(compiled(x[2])[1] for x in r['cold'])} | "
                f"{median_range(x[0] for x in r['warm'])} | {median_range(x[1] for x in r['warm'])} |")
        if after:
            line += (f" {median_range(x[0] for x in after[name])} | "
                     f"{max(len(x[2]['compiles']) for x in after[name])} |")
        out(line)
    if warmups:
        out()
        out(f"`envbake warmup` on an empty cache: wall {median_range(x[0] for x in warmups)} s, "
            f"CPU {median_range(x[1] for x in warmups)} s (its processes included).")
    for name, r in results.items():
        out()
        out(f"{name}, cold, per kernel (median of {len(r['cold'])}; run = time in its calls "
            "less its compile):")
        out()
        out("| kernel | compile wall s | compile CPU s | calls | run wall s |")
        out("|---|---:|---:|---:|---:|")
        for n, w, c, calls, spent in kernel_rows(r["cold"]):
            out(f"| {n} | {w:.2f} | {c:.2f} | {calls} | {spent:.3f} |")
    out()


def batch(python, tmp, out, count=20):
    """`count` bakes of data_synthetic/sky_sun.hdr (warm cache): one process each, in turn and
    two at a time with --threads 1 (examples/Makefile under make -j2), against one --each."""
    from run import REPO, run_process
    exe = os.path.join(os.path.dirname(python), "envbake")
    folder = os.path.join(tmp, "batch")
    os.makedirs(folder, exist_ok=True)
    inputs = []
    for k in range(count):
        inputs.append(os.path.join(folder, f"sky{k:02d}.hdr"))
        shutil.copy(os.path.join(REPO, "data_synthetic", "sky_sun.hdr"), inputs[-1])
    run_process([exe, "bake", inputs[0], "-o", os.path.join(tmp, "warm")])
    rows = []
    wall = cpu = 0.0
    for k, path in enumerate(inputs):
        w, c, _ = run_process([exe, "bake", path, "-o", os.path.join(tmp, "one", str(k))])
        wall, cpu = wall + w, cpu + c
    rows.append((f"{count} processes, one after another", wall, cpu))
    import time
    from concurrent.futures import ThreadPoolExecutor
    start = time.perf_counter()
    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda k: run_process([exe, "--threads", "1", "bake", inputs[k], "-o",
                                                    os.path.join(tmp, "two", str(k))]),
                             range(count)))
    rows.append((f"{count} processes, two at a time, --threads 1 (make -j2)",
                 time.perf_counter() - start, sum(r[1] for r in runs)))
    w, c, _ = run_process([exe, "bake", *inputs, "--each", "-o", os.path.join(tmp, "each")])
    rows.append((f"one `bake --each` of {count}", w, c))
    out(f"Batches: {count} bakes of data_synthetic/sky_sun.hdr (512x256, default options), warm "
        "cache:")
    out()
    out("| how | wall s | CPU s |")
    out("|---|---:|---:|")
    for label, w, c in rows:
        out(f"| {label} | {w:.1f} | {c:.1f} |")
    out()


def main(argv=None, python=None, output=None, lines=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="cold runs per command (default 3)")
    ap.add_argument("--baseline", default=None,
                    help="another interpreter whose envbake runs the same commands beside ours")
    ap.add_argument("--commands", default=None,
                    help="comma-separated first words of the commands to run (default: all)")
    ap.add_argument("--no-warmup", action="store_true", help="skip the runs after envbake warmup")
    ap.add_argument("--batch", type=int, default=20,
                    help="bakes in the batch comparison (0: none; default 20)")
    ap.add_argument("--output", default=output or os.path.join(HERE, "coldstart_results.md"))
    args = ap.parse_args(argv)
    python = python or sys.executable
    text = []

    def out(s=""):
        print(s, flush=True)
        text.append(s)

    out("# envbake on an empty numba cache")
    out()
    shown = " ".join(argv if argv is not None else sys.argv[1:])
    out(f"`python benchmarks/coldstart.py {shown}`, "
        f"{os.cpu_count()} cores (shared with other work: CPU seconds are the steadier figure). "
        "Whole processes; cold = NUMBA_CACHE_DIR an empty folder; warm = the same command again "
        "with the cache it filled.")
    out()
    with tempfile.TemporaryDirectory(prefix="envbake-coldstart-") as tmp:
        runs = [("ours", python)] + ([("baseline", args.baseline)] if args.baseline else [])
        for label, exe in runs:
            only = args.commands.split(",") if args.commands else None
            report(label, exe, *measure(exe, args.repeat, tmp, only, not args.no_warmup), out)
        if args.batch:
            batch(python, tmp, out, args.batch)
    with open(args.output, "w") as f:
        f.write("\n".join(text) + "\n")
    if lines is not None:
        lines.extend(text)
    return text


if __name__ == "__main__":
    main()
