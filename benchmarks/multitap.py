"""Specular lookups on the photographed HDRIs: split-sum, dominant direction and envbake's
multi-tap tables (K = 2, 3, 4) against the brute-force definition, per n.v band and
roughness band. `python benchmarks/multitap.py [--output FILE] [--hdris N]`; run.py runs it too.

Error = sum |L_method - L_ref| / sum L_ref over the points of a band (RGB), L_ref summed over
every source texel (tests/naive.py: D G2 / (4 n.v) with F = 1), L_method what a shader
computes from the default bake (envbake.shade_environment: trilinear chain lookups, the LUT).
Points: an orthographic camera looking at a sphere from 5 directions (4 on the horizon, 1 from
45 degrees above); on each, 40 normals per n.v band with n.v uniform in the band and the
azimuth about the view uniform; 2 or 3 roughness values per roughness band.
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
ROUGHNESS_BANDS = ((0.1, 0.3, (0.15, 0.25)), (0.3, 0.6, (0.3, 0.4, 0.5)), (0.6, 1.0, (0.7, 0.9)))
METHODS = (("split-sum", None), ("dominant", None), ("multitap", 2), ("multitap", 3),
           ("multitap", 4))
PER_BAND = 40


def method_name(method, taps):
    return method if taps is None else f"multitap K={taps}"


def fetches(method, taps):
    """Texture fetches per pixel: the LUT, the taps table (K), the chain (K trilinear)."""
    return 2 if taps is None else 1 + 2 * taps


def points(seed=0):
    """(normals, views, n.v band index) of the camera setup."""
    rng = np.random.default_rng(seed)
    cameras = [np.array([math.sin(a), 0.0, math.cos(a)]) for a in np.arange(4) * math.pi / 2]
    cameras.append(np.array([0.0, math.sqrt(0.5), math.sqrt(0.5)]))
    normals, views, bands = [], [], []
    for c in cameras:
        t = np.cross(c, [0.0, 1.0, 0.0] if abs(c[1]) < 0.9 else [1.0, 0.0, 0.0])
        t /= np.linalg.norm(t)
        b = np.cross(c, t)
        for k, (lo, hi) in enumerate(NOV_BANDS):
            cos = rng.uniform(max(lo, 0.01), hi, PER_BAND)
            phi = rng.uniform(0, 2 * math.pi, PER_BAND)
            sin = np.sqrt(1 - cos * cos)
            n = cos[:, None] * c + (sin * np.cos(phi))[:, None] * t + (sin * np.sin(phi))[:, None] * b
            normals.append(n)
            views.append(np.broadcast_to(c, n.shape))
            bands.append(np.full(PER_BAND, k))
    return np.concatenate(normals), np.concatenate(views), np.concatenate(bands)


def hdri_errors(path, lut):
    """{(method, taps): errors (n.v band, roughness band)} for one HDRI."""
    import envbake
    from naive import ggx_specular_brute_force
    env = envbake.load_environment(path)
    chain = envbake.prefilter(env)
    pixels = env.latlong(env.pixels.shape[1])
    n, v, band = points()
    errors = {m: np.zeros((len(NOV_BANDS), len(ROUGHNESS_BANDS))) for m in METHODS}
    for j, (_, _, values) in enumerate(ROUGHNESS_BANDS):
        ref = np.concatenate([ggx_specular_brute_force("latlong", pixels, n, v, r) for r in values])
        got = {m: np.concatenate([envbake.shade_environment(chain, lut, n, v, r, method=m[0],
                                                            taps=m[1]) for r in values])
               for m in METHODS}
        bands = np.concatenate([band] * len(values))
        for i in range(len(NOV_BANDS)):
            sel = bands == i
            total = ref[sel].sum()
            for m in METHODS:
                errors[m][i, j] = np.abs(got[m][sel] - ref[sel]).sum() / total
    return errors


def run(paths, out):
    """Measure every HDRI; write the tables through out(line); returns whether the targets hold."""
    import envbake
    lut = envbake.brdf_lut()
    start = time.time()
    per_hdri = {name: hdri_errors(path, lut) for name, path in paths.items()}
    seconds = time.time() - start
    mean = {m: np.mean([e[m] for e in per_hdri.values()], axis=0) for m in METHODS}
    out(f"Mean over the {len(paths)} HDRIs of the error per band (sum |L - L_ref| / sum L_ref), "
        f"{PER_BAND * 5} points per n.v band and roughness value; {seconds:.0f} s for the whole "
        "measurement. Fetches: texture reads per pixel (LUT, taps table, chain).")
    out()
    header = " | ".join(f"n.v {lo:g}-{hi:g}, r {rlo:g}-{rhi:g}" for lo, hi in NOV_BANDS
                        for rlo, rhi, _ in ROUGHNESS_BANDS)
    out(f"| method | fetches | {header} |")
    out("|---|---:|" + "---:|" * (len(NOV_BANDS) * len(ROUGHNESS_BANDS)))
    for m in METHODS:
        cells = " | ".join(f"{mean[m][i, j] * 100:.2f}%" for i in range(len(NOV_BANDS))
                           for j in range(len(ROUGHNESS_BANDS)))
        out(f"| {method_name(*m)} | {fetches(*m)} | {cells} |")
    dom = mean[("dominant", None)]
    k4, k2 = mean[("multitap", 4)], mean[("multitap", 2)]
    grazing = [k4[0, j] <= 0.5 * dom[0, j] for j in range(len(ROUGHNESS_BANDS))]
    below = [k2[0, j] < dom[0, j] for j in range(len(ROUGHNESS_BANDS))]
    elsewhere = [mean[("multitap", K)][i, j] <= dom[i, j] for K in (2, 3, 4)
                 for i in range(1, len(NOV_BANDS)) for j in range(len(ROUGHNESS_BANDS))]
    out()
    out("Targets (on the mean over the HDRIs): at n.v < 0.25, K = 4 at most half the error of "
        f"dominant: {sum(grazing)}/{len(grazing)} roughness bands "
        f"({', '.join(f'{k4[0, j] / dom[0, j]:.2f}x' for j in range(len(ROUGHNESS_BANDS)))}); "
        f"K = 2 below dominant: {sum(below)}/{len(below)}; elsewhere every K at most dominant: "
        f"{sum(elsewhere)}/{len(elsewhere)} cells.")
    halved = sum(bool(np.all(e[("multitap", 4)][0] <= 0.5 * e[("dominant", None)][0]))
                 for e in per_hdri.values())
    out(f"Per HDRI: K = 4 at most half of dominant in every roughness band at n.v < 0.25 on "
        f"{halved}/{len(paths)} HDRIs.")
    out()
    out("| HDRI | " + " | ".join(f"n.v < 0.25, r {rlo:g}-{rhi:g}: dominant / K=2 / K=4"
                                 for rlo, rhi, _ in ROUGHNESS_BANDS) + " |")
    out("|---|" + "---:|" * len(ROUGHNESS_BANDS))
    for name, e in per_hdri.items():
        out(f"| {name} | " + " | ".join(
            f"{e[('dominant', None)][0, j] * 100:.2f}% / {e[('multitap', 2)][0, j] * 100:.2f}% / "
            f"{e[('multitap', 4)][0, j] * 100:.2f}%" for j in range(len(ROUGHNESS_BANDS))) + " |")
    return all(grazing) and all(below) and all(elsewhere)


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
