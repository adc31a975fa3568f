"""Specular lookups on the photographed HDRIs: split-sum, dominant direction and envbake's
multi-tap tables (K = 2, 3, 4) against the brute-force definition, per n.v band and
roughness band. `python benchmarks/multitap.py [--output FILE] [--hdris N]`; run.py runs it too.

Error = sum |L_method - L_ref| / sum L_ref over the points of a band (RGB), L_ref summed over
every source texel (tests/naive.py: D G2 / (4 n.v) with F = 1), L_method what a shader
computes from the default bake (envbake.shade_environment: trilinear chain lookups, the LUT).
Points: an orthographic camera looking at a sphere from 5 directions (4 on the horizon, 1 from
45 degrees above); on each, for every (n.v band, roughness band), 96 normals with n.v uniform in
the band and the azimuth about the view uniform, each with its own roughness uniform in the
band (so the roughness between the table's nodes, where the shader blends them, is measured).
"""
import argparse
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "tests"))

NOV_BANDS = ((0.0, 0.25), (0.25, 0.5), (0.5, 1.0))
ROUGHNESS_BANDS = ((0.1, 0.3), (0.3, 0.6), (0.6, 1.0))
METHODS = (("split-sum", None), ("dominant", None), ("multitap", 2), ("multitap", 3),
           ("multitap", 4))
PER_BAND = 96
SAME = 1e-5        # relative: the table's weights are stored to 6 digits, so where it holds the
                   # dominant direction its lookup is dominant's times (1 +- 1e-6)


def method_name(method, taps):
    return method if taps is None else f"multitap K={taps}"


def fetches(method, taps):
    """Texture fetches per pixel: the LUT, the taps table (K), the chain (K trilinear)."""
    return 2 if taps is None else 1 + 2 * taps


def points(seed=0):
    """(normals, views, roughness, n.v band index, roughness band index) of the camera setup."""
    rng = np.random.default_rng(seed)
    cameras = [np.array([math.sin(a), 0.0, math.cos(a)]) for a in np.arange(4) * math.pi / 2]
    cameras.append(np.array([0.0, math.sqrt(0.5), math.sqrt(0.5)]))
    normals, views, roughness, nov_bands, roughness_bands = [], [], [], [], []
    for c in cameras:
        t = np.cross(c, [0.0, 1.0, 0.0] if abs(c[1]) < 0.9 else [1.0, 0.0, 0.0])
        t /= np.linalg.norm(t)
        b = np.cross(c, t)
        for k, (lo, hi) in enumerate(NOV_BANDS):
            for j, (rlo, rhi) in enumerate(ROUGHNESS_BANDS):
                cos = rng.uniform(max(lo, 0.01), hi, PER_BAND)
                phi = rng.uniform(0, 2 * math.pi, PER_BAND)
                sin = np.sqrt(1 - cos * cos)
                n = cos[:, None] * c + (sin * np.cos(phi))[:, None] * t + (sin * np.sin(phi))[:, None] * b
                normals.append(n)
                views.append(np.broadcast_to(c, n.shape))
                roughness.append(rng.uniform(rlo, rhi, PER_BAND))
                nov_bands.append(np.full(PER_BAND, k))
                roughness_bands.append(np.full(PER_BAND, j))
    return tuple(np.concatenate(x) for x in (normals, views, roughness, nov_bands, roughness_bands))


def hdri_errors(path, lut):
    """{(method, taps): errors (n.v band, roughness band)} for one HDRI."""
    import envbake
    from naive import ggx_specular_brute_force
    env = envbake.load_environment(path)
    chain = envbake.prefilter(env)
    pixels = env.latlong(env.pixels.shape[1])
    n, v, r, nov_band, roughness_band = points()
    ref = ggx_specular_brute_force("latlong", pixels, n, v, r)
    errors = {}
    for m in METHODS:
        got = envbake.shade_environment(chain, lut, n, v, r, method=m[0], taps=m[1])
        e = np.zeros((len(NOV_BANDS), len(ROUGHNESS_BANDS)))
        for i in range(len(NOV_BANDS)):
            for j in range(len(ROUGHNESS_BANDS)):
                sel = (nov_band == i) & (roughness_band == j)
                e[i, j] = np.abs(got[sel] - ref[sel]).sum() / ref[sel].sum()
        errors[m] = e
    return errors


def band_names():
    return [f"n.v {lo:g}-{hi:g}, r {rlo:g}-{rhi:g}" for lo, hi in NOV_BANDS for rlo, rhi in ROUGHNESS_BANDS]


def run(paths, out):
    """Measure every HDRI; write the tables through out(line); returns whether multitap (every
    K) is at most dominant in every band on every HDRI."""
    import envbake
    lut = envbake.brdf_lut()
    start = time.time()
    per_hdri = {name: hdri_errors(path, lut) for name, path in paths.items()}
    seconds = time.time() - start
    mean = {m: np.mean([e[m] for e in per_hdri.values()], axis=0) for m in METHODS}
    nb, rb = len(NOV_BANDS), len(ROUGHNESS_BANDS)
    out(f"Mean over the {len(paths)} HDRIs of the error per band (sum |L - L_ref| / sum L_ref), "
        f"{PER_BAND * 5} points per band; {seconds:.0f} s for the whole measurement. Fetches: "
        "texture reads per pixel (LUT, taps table, chain).")
    out()
    out(f"| method | fetches | {' | '.join(band_names())} |")
    out("|---|---:|" + "---:|" * (nb * rb))
    for m in METHODS:
        cells = " | ".join(f"{mean[m][i, j] * 100:.2f}%" for i in range(nb) for j in range(rb))
        out(f"| {method_name(*m)} | {fetches(*m)} | {cells} |")
    dominant = ("dominant", None)
    tapped = [m for m in METHODS if m[0] == "multitap"]
    ratio = {m: np.array([e[m] / e[dominant] for e in per_hdri.values()]) for m in tapped}
    names = list(per_hdri)
    wins = sum(int((ratio[m] <= 1.0 + SAME).sum()) for m in tapped)
    cells_total = sum(ratio[m].size for m in tapped)
    out()
    out(f"**Never worse than dominant**: multitap at most dominant's error in {wins} of "
        f"{cells_total} (K, band, HDRI) cells ({len(tapped)} K x {nb * rb} bands x {len(paths)} "
        "HDRIs). The worst HDRI per band, multitap / dominant (1.000: the table holds the "
        "dominant direction there, the same lookup to the weights' six digits):")
    out()
    out(f"| K | {' | '.join(band_names())} |")
    out("|---|" + "---:|" * (nb * rb))
    for m in tapped:
        worst = ratio[m].reshape(len(names), -1)
        cells = " | ".join(f"{worst[:, c].max():.3f} ({names[int(worst[:, c].argmax())]})"
                           for c in range(nb * rb))
        out(f"| K={m[1]} | {cells} |")
    for i, (lo, hi) in enumerate(NOV_BANDS):
        out()
        out(f"Per HDRI at n.v {lo:g}-{hi:g}: dominant / K=2 / K=3 / K=4")
        out()
        out("| HDRI | " + " | ".join(f"r {rlo:g}-{rhi:g}" for rlo, rhi in ROUGHNESS_BANDS) + " |")
        out("|---|" + "---:|" * rb)
        for name, e in per_hdri.items():
            out(f"| {name} | " + " | ".join(
                " / ".join(f"{e[m][i, j] * 100:.2f}%" for m in (dominant, *tapped))
                for j in range(rb)) + " |")
    return wins == cells_total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", default=os.path.join(HERE, "multitap_results.md"))
    ap.add_argument("--hdris", type=int, default=None, help="only the first N HDRIs")
    args = ap.parse_args()
    sys.path.insert(0, HERE)
    from run import real_hdris
    paths = real_hdris()
    if args.hdris:
        paths = dict(list(paths.items())[:args.hdris])
    lines = []

    def out(s=""):
        print(s, flush=True)
        lines.append(s)
    out("# Specular lookups: split-sum, dominant, multi-tap")
    out()
    out(__doc__.split("\n\n")[1].replace("\n", " "))
    out()
    ok = run(paths, out)
    with open(args.output, "w") as f:
        f.write("\n".join(lines) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
