"""The runtime probe filter (`--method fast`) against the definition and against `accurate`:
`python benchmarks/fastfilter.py [--output FILE] [--hdris N] [--repeats R]`.

Per input (the bundled sun sky and the 18 photographed HDRIs of @pmndrs/assets), per level:
the mean relative luminance error of `envbake.prefilter(env, method="fast")` (256 face, 6
levels) against tests/naive.py with benchmarks/run.py's harness (chain_errors: level 0 against
the area average at 1000 texels, levels >= 1 against the brute-force sum at 200); beside it,
Activision's quad_32 anchor of issue 31. Then the reads per texel per level, and the whole
`envbake prefilter` process, fast against accurate, in the same run (1024 x 512 -> 256, warm
numba cache, median of R runs; the machine is shared, so timings are noisy).

The definitions are cached in benchmarks/inputs/fastfilter_refs (they take most of the time).
"""
import argparse
import os
import pickle
import statistics
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import run  # noqa: E402  (benchmarks/run.py: the harness of the accurate figures)

REFS = os.path.join(run.INPUTS, "fastfilter_refs")
# Activision's quad_32 emulated against brute-force GGX on 5 photographed HDRIs, 128^2 probe,
# 7 levels (issue 31): mean error at its levels 1-6 (64^2 .. 2^2), texture reads 64-96 a texel
ANCHOR = {"faces": "64 .. 2", "errors": [2.2, 2.3, 3.0, 4.5, 10.6, 11.4], "reads": "64-96"}


def references(name, path):
    """run.chain_errors' reference dict for `path`, cached on disk."""
    os.makedirs(REFS, exist_ok=True)
    cache = os.path.join(REFS, f"{name}.pkl")
    if os.path.exists(cache):
        with open(cache, "rb") as f:
            return pickle.load(f)
    return {}


def keep(name, reference):
    with open(os.path.join(REFS, f"{name}.pkl.tmp"), "wb") as f:
        pickle.dump(reference, f)
    os.replace(os.path.join(REFS, f"{name}.pkl.tmp"), os.path.join(REFS, f"{name}.pkl"))


def accuracy(inputs):
    """{name: [error per level]} of --method fast, and the seconds of the chain in-process."""
    import envbake
    rows, seconds = {}, {}
    for name, path in inputs.items():
        env = envbake.load_environment(path)
        t0 = time.perf_counter()
        chain = envbake.prefilter(env, method="fast")
        seconds[name] = time.perf_counter() - t0
        reference = references(name, path)
        rows[name] = run.chain_errors(path, chain, reference)
        keep(name, reference)
        print(f"{name:10s} " + " ".join(f"{100 * e:6.2f}" for e in rows[name]), flush=True)
    return rows, seconds


def timings(repeats):
    """Whole `envbake prefilter` processes, accurate and fast, 1024 x 512 -> 256: (wall, cpu, rss)."""
    exe = run.envbake_exe()
    sky = run.make_inputs((1024, 1024))["sky1024"]
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for method in ("accurate", "fast"):
            args = [exe, "prefilter", sky, "--method", method, "-o", os.path.join(tmp, f"{method}.dds"), "-q"]
            run.run_process(args)                                   # warm the numba cache
            out[method] = run.whole_process(args, repeats)
    return out


def report(rows, seconds, times, tables):
    from envbake.lighting.specular import roughness_of_levels
    levels = tables.levels
    lines = ["# The runtime probe filter (`--method fast`) on the photographed HDRIs", "",
             f"`python benchmarks/fastfilter.py` on {run.machine()}.", "",
             "Mean relative luminance error (%) per level against tests/naive.py (benchmarks/run.py's "
             "chain_errors: level 0 against the area average at 1000 texels, levels >= 1 against the "
             "brute-force sum at 200 random texels); 256 face, 6 levels.", "",
             "| input | " + " | ".join(f"L{i} ({256 >> i}², r {r:.1f})" for i, r in enumerate(roughness_of_levels(levels)))
             + " | worst L≥1 |",
             "|---|" + "---:|" * (levels + 1)]
    for name, errors in rows.items():
        lines.append(f"| {name} | " + " | ".join(f"{100 * e:.2f}" for e in errors)
                     + f" | {100 * max(errors[1:]):.2f} |")
    worst = np.max([e for e in rows.values()], axis=0)
    lines.append("| **worst** | " + " | ".join(f"**{100 * e:.2f}**" for e in worst)
                 + f" | **{100 * max(worst[1:]):.2f}** |")
    over = [(name, i) for name, e in rows.items() for i in range(1, levels) if e[i] > 0.02]
    lines += ["", f"Levels >= 1 above 2%: {len(over)} of {len(rows) * (levels - 1)}"
              + (": " + ", ".join(f"{n} L{i}" for n, i in over) if over else "") + ".", "",
              f"Anchor (issue 31): Activision's quad_32, 128² probe, levels 1-6 ({ANCHOR['faces']}): "
              + " / ".join(f"{e}" for e in ANCHOR["errors"]) + f" % mean on 5 HDRIs, {ANCHOR['reads']} reads.",
              "", "| level | face | taps | reads per texel (taps + table texels + hot cells) |", "|---:|---:|---:|---:|"]
    for level in range(1, levels):
        lines.append(f"| {level} | {256 >> level} | {tables.taps[level].shape[1]} | {tables.reads(level)} |")
    lines += ["", "Whole process, `envbake prefilter sky1024.exr` (1024 x 512 -> 256, warm numba cache, "
              "median; shared 2-core machine):", "", "| method | wall s | CPU s | peak RSS MiB |", "|---|---:|---:|---:|"]
    for method, (wall, cpu, rss) in times.items():
        lines.append(f"| {method} | {wall:.2f} | {cpu:.2f} | {rss:.0f} |")
    lines.append(f"| fast / accurate | {times['fast'][0] / times['accurate'][0]:.2f} | "
                 f"{times['fast'][1] / times['accurate'][1]:.2f} | |")
    lines += ["", f"In-process chain (load excluded), median over the inputs: "
              f"{statistics.median(seconds.values()):.2f} s."]
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", default=os.path.join(HERE, "fastfilter_results.md"))
    ap.add_argument("--hdris", type=int, default=18, help="how many of the 18 HDRIs")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    from envbake.lighting import fastfilter
    inputs = {"sun": os.path.join(run.REPO, "data_synthetic", "sky_sun.hdr")}
    inputs.update(list(run.real_hdris().items())[:args.hdris])
    rows, seconds = accuracy(inputs)
    times = timings(args.repeats)
    text = report(rows, seconds, times, fastfilter.load_tables())
    print(text)
    with open(args.output, "w") as f:
        f.write(text)


if __name__ == "__main__":
    main()
