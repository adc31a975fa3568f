"""`preview --compare-methods`: one sphere, specular only (GGX, F = 1), shaded four ways side
by side: split-sum, dominant direction, multi-tap (envbake's K-tap table), and the brute-force
definition summed over the source's texels; under each lookup, its error map.

    +--------------------------------------------------------------------------+
    |  brute force:  L(n, v) = sum over source texels of                       |
    |                L(l) D(h) G2(v, l) / (4 n.v) omega,  n.l > 0              |
    |  lookups:      lighting/specular_lookup.py, from the bake's chain + LUT  |
    +--------------------------------------------------------------------------+

Orthographic spheres seen from +Z, the environment behind as in `preview`. The error maps
show |L_method - L_ref| / L_ref of the luminance, black 0 to white ERROR_RANGE; the caption
gives each method's error (sum |L - L_ref| / sum L_ref) over the sphere and at n.v < 0.25,
where the true lobe stretches and leans towards n.
"""
import math

import numpy as np
from numba import njit, prange

from ..config import NJIT_PARALLEL
from ..lighting.brdf import d_ggx, v_smith_ggx_correlated
from ..lighting.colour import luminance_weights
from ..lighting.multitap import table_for
from ..lighting.specular_lookup import shade
from ..sphere.geometry import latlong_directions, latlong_solid_angles
from .preview import caption, tonemap

ERROR_RANGE = 0.25
BRUTE_FORCE_WIDTH = 256          # the source is area-reduced to this width for the sum
ROUGHNESS = 0.5


@njit(**NJIT_PARALLEL)
def _brute_force(normals, views, alphas, dirs, omega, radiance):
    out = np.zeros((normals.shape[0], 3))
    for p in prange(normals.shape[0]):
        nx, ny, nz = normals[p, 0], normals[p, 1], normals[p, 2]
        vx, vy, vz = views[p, 0], views[p, 1], views[p, 2]
        alpha = alphas[p]
        NoV = max(nx * vx + ny * vy + nz * vz, 1e-4)
        for t in range(dirs.shape[0]):
            lx, ly, lz = dirs[t, 0], dirs[t, 1], dirs[t, 2]
            NoL = nx * lx + ny * ly + nz * lz
            if NoL <= 0.0:
                continue
            hx, hy, hz = vx + lx, vy + ly, vz + lz
            inv = 1.0 / math.sqrt(max(hx * hx + hy * hy + hz * hz, 1e-30))
            NoH = (nx * hx + ny * hy + nz * hz) * inv
            f = d_ggx(NoH, alpha) * v_smith_ggx_correlated(NoV, NoL, alpha) * NoL * omega[t]
            out[p, 0] += f * radiance[t, 0]
            out[p, 1] += f * radiance[t, 1]
            out[p, 2] += f * radiance[t, 2]
    return out


def brute_force(env, normals, view, roughness, width=BRUTE_FORCE_WIDTH):
    """The definition summed over the source (area-reduced to `width`, None: the source's own
    latlong width) at normals (N, 3), views (3,) or (N, 3) and roughness (scalar or (N,)): (N, 3)."""
    full = env.pixels.shape[1] if env.kind == "latlong" else 4 * env.pixels.shape[1]
    img = env.latlong(full if width is None else min(width, full))
    h, w = img.shape[:2]
    dirs = np.ascontiguousarray(latlong_directions(w, h).reshape(-1, 3), np.float64)
    omega = np.ascontiguousarray(np.broadcast_to(latlong_solid_angles(w, h)[:, None], (h, w)).reshape(-1), np.float64)
    normals = np.ascontiguousarray(normals, np.float64)
    views = np.ascontiguousarray(np.broadcast_to(np.asarray(view, np.float64), normals.shape))
    alphas = np.ascontiguousarray(np.broadcast_to(np.asarray(roughness, np.float64) ** 2, normals.shape[:1]))
    return _brute_force(normals, views, alphas, dirs, omega,
                        np.ascontiguousarray(img.reshape(-1, 3), np.float64))


def compare_methods_image(env, data, width=1024, roughness=ROUGHNESS, taps=4, exposure=0.0):
    """The picture, tone-mapped and sRGB-encoded: the four spheres, the three error maps, a
    caption."""
    table = table_for(len(data.specular), taps, "ggx" if data.exponents is None else "phong",
                      "--compare-methods")
    cell = width // 4
    radius = 0.45 * cell
    ys, xs = np.mgrid[0:cell, 0:cell]
    lx = (xs + 0.5 - cell / 2) / radius
    ly = -(ys + 0.5 - cell / 2) / radius
    inside = lx * lx + ly * ly < 1.0
    normals = np.stack([lx, ly, np.sqrt(np.maximum(1 - lx * lx - ly * ly, 0))], -1)[inside]
    view = np.array([0.0, 0.0, 1.0])
    ref = brute_force(env, normals, view, roughness)
    methods = [("split-sum", None), ("dominant", None), ("multitap", table)]
    weights = np.asarray(luminance_weights(env.colour_space), np.float64)
    grazing = normals[:, 2] < 0.25
    spheres, maps, words = [], [], []
    for method, tab in methods:
        got = shade(data.specular, data.lut, normals, view, roughness, method, tab)
        err = np.abs(got @ weights - ref @ weights) / np.maximum(ref @ weights, 1e-12)
        total = np.abs(got - ref).sum() / ref.sum()
        at_grazing = np.abs(got[grazing] - ref[grazing]).sum() / ref[grazing].sum()
        name = method if method != "multitap" else f"multitap K={taps}"
        words.append(f"{name} {total * 100:.1f}% (n.v < 0.25: {at_grazing * 100:.1f}%)")
        spheres.append(got)
        maps.append(err)
    spheres.append(ref)
    background = np.zeros((cell, cell, 3), np.float32) + 0.02
    top = []
    for values in spheres:
        img = background.copy()
        img[inside] = values
        top.append(tonemap(img, exposure))
    bottom = []
    for err in maps:
        img = np.zeros((cell, cell, 3), np.float32)
        img[inside] = np.clip(err / ERROR_RANGE, 0, 1)[:, None]
        bottom.append(img)
    bottom.append(np.zeros((cell, cell, 3), np.float32))
    body = np.concatenate([np.concatenate(top, 1), np.concatenate(bottom, 1)], 0)
    lines = [f"envbake specular lookups at roughness {roughness:g}, GGX with F = 1, specular only: "
             f"split-sum, dominant direction, multitap K={taps}, brute force (the source summed); "
             f"below, |L - L_ref| / L_ref, black 0 .. white {ERROR_RANGE * 100:.0f}%",
             "error (sum |L - L_ref| / sum L_ref): " + "; ".join(words)
             + f"; tone mapping ACES filmic, exposure {exposure:+g} EV"]
    return np.concatenate([body, caption(cell * 4, lines)])
