"""A deterministic set of rectangular lights for judging LTC tables against brute force, and
the figures reported for it (tests and benchmarks share them).

Shading frame: n = +Z, v = (sin theta, 0, cos theta). For each roughness 0.1 .. 1 and NoV
0.05 .. 1, four rectangles: small and centred on the mirror direction, large, tilted and
centred, in the lobe's tail (40 degrees round the normal from the mirror direction), and one
standing on the horizon (half of it below)."""
import math

import numpy as np

ROUGHNESS = tuple(round(0.1 * k, 1) for k in range(1, 11))
NOV = (0.05, 0.25, 0.5, 0.75, 1.0)
BANDS = (("< 0.3", 0.0, 0.3), ("0.3-0.6", 0.3, 0.6), ("> 0.6", 0.6, 1.01))


def rectangle(direction, distance, half_w, half_h, tilt_deg=0.0):
    """Corners (4, 3), in order, of a rectangle at `distance` along `direction`, facing the
    origin, tilted about its horizontal axis."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    up = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(up, d)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    t = math.radians(tilt_deg)
    e2 = math.cos(t) * e2 + math.sin(t) * d
    c = distance * d
    return np.array([c + half_w * e1 + half_h * e2, c - half_w * e1 + half_h * e2,
                     c - half_w * e1 - half_h * e2, c + half_w * e1 - half_h * e2])


def cases():
    """[(roughness, NoV, kind, vertices)] of the 200 lights."""
    out = []
    for r in ROUGHNESS:
        for NoV in NOV:
            s = math.sqrt(1 - NoV * NoV)
            mirror = np.array([-s, 0.0, NoV])
            phi = math.radians(40.0)
            tail = np.array([-s * math.cos(phi), s * math.sin(phi), NoV])
            if NoV > 0.9:
                tail = np.array([math.sin(math.radians(50)), 0.0, math.cos(math.radians(50))])
            horizon = np.array([-0.6, 0.8, 0.0])
            out += [(r, NoV, "centred", rectangle(mirror, 2.0, 0.15, 0.1)),
                    (r, NoV, "centred", rectangle(mirror, 1.5, 0.8, 0.5, tilt_deg=30)),
                    (r, NoV, "tail", rectangle(tail, 3.0, 0.6, 0.4)),
                    (r, NoV, "horizon", rectangle(horizon, 2.5, 0.7, 0.5))]
    return out


def view(NoV):
    return np.array([math.sqrt(1 - NoV * NoV), 0.0, NoV])


def figures(results):
    """results: [(roughness, kind, ltc, reference, albedo)] -> {band: figures}."""
    out = {}
    for name, lo, hi in BANDS:
        rows = [r for r in results if lo <= r[0] < hi]
        ltc = np.array([r[2] for r in rows])
        ref = np.array([r[3] for r in rows])
        albedo = np.array([r[4] for r in rows])
        of_albedo = np.abs(ltc - ref) / albedo
        centred = [abs(r[2] - r[3]) / r[3] for r in rows if r[1] == "centred" and r[3] > 0]
        out[name] = {"albedo mean": float(of_albedo.mean()),
                     "albedo p95": float(np.percentile(of_albedo, 95)),
                     "energy": float(np.abs(ltc - ref).sum() / ref.sum()),
                     "relative centred": float(np.mean(centred)), "cases": len(rows)}
    return out
