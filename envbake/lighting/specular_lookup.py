"""What a shader computes from a bake for the specular of a GGX surface with F = 1 (unit
albedo), by three methods, on the CPU (`envbake.shade_environment`):

    +--------------------------------------------------------------------------+
    |  split-sum   P(r, lod) DFG1                                              |
    |  dominant    P(d, lod) DFG1,  d = normalize(mix(n, r, (1-a)(sqrt(1-a)+a))) |
    |  multitap    sum_k w_k P(d_k, lod_k) DFG1,  d_k = normalize(mix(n, r, s_k)) |
    |              s_k = ds_k + (1-a)(sqrt(1-a)+a)                              |
    |  lod = roughness (L - 1);  DFG1 = LUT scale + bias at (n.v, roughness)   |
    +--------------------------------------------------------------------------+

P is the prefiltered chain sampled trilinearly with seamless filtering (as a GPU samples a
cube map); (ds_k, lod_k, w_k) come from the multi-tap table (multitap.py) interpolated
bilinearly between its nodes, as the shader's texture lookup does (shaders.py); ds is relative
to the dominant direction's mix factor, so a node holding the dominant direction (ds = 0,
lod = roughness (L - 1)) reads exactly what `dominant` reads. The first is
Karis 2013, the second Lagarde & de Rousiers 2014 (Frostbite), the third envbake's fit.
"""
import math

import numpy as np
from numba import njit, prange

from ..config import NJIT, NJIT_PARALLEL
from ..sphere.resample import bilinear_clamped, pad_pyramid, sample_cube_trilinear
from .multitap import tap_direction

METHODS = ("split-sum", "dominant", "multitap")
NO_TABLE = np.zeros((2, 2, 1, 3))          # the table argument of the single-lookup methods


@njit(**NJIT)
def table_taps(table, NoV, roughness, out):
    """The K taps at (n.v, roughness): bilinear between the table's nodes (i/(G - 1) on both
    axes), clamped; out (K, 3) rows (ds, lod, w)."""
    grid = table.shape[0]
    fx = min(max(NoV, 0.0), 1.0) * (grid - 1)
    fy = min(max(roughness, 0.0), 1.0) * (grid - 1)
    x0 = min(int(fx), grid - 2)
    y0 = min(int(fy), grid - 2)
    tx = fx - x0
    ty = fy - y0
    for k in range(table.shape[2]):
        for c in range(3):
            out[k, c] = ((1 - ty) * ((1 - tx) * table[y0, x0, k, c] + tx * table[y0, x0 + 1, k, c])
                         + ty * ((1 - tx) * table[y0 + 1, x0, k, c] + tx * table[y0 + 1, x0 + 1, k, c]))


@njit(**NJIT)
def prefiltered(pyr, offsets, sizes, table, method, nx, ny, nz, vx, vy, vz, roughness, taps):
    """sum_k w_k P(d_k, lod_k): the chain's part of the lookup (method 0 split-sum, 1
    dominant, 2 multitap with `table`); `taps` a (K, 3) scratch array."""
    NoV = nx * vx + ny * vy + nz * vz
    rx, ry, rz = 2.0 * NoV * nx - vx, 2.0 * NoV * ny - vy, 2.0 * NoV * nz - vz
    lod = roughness * (sizes.shape[0] - 1)
    count = 1
    if method == 0:
        taps[0, 0], taps[0, 1], taps[0, 2] = 1.0, lod, 1.0
    else:
        a = roughness * roughness
        s_dominant = (1.0 - a) * (math.sqrt(1.0 - a) + a)
        if method == 1:
            taps[0, 0], taps[0, 1], taps[0, 2] = s_dominant, lod, 1.0
        else:
            count = table.shape[2]
            table_taps(table, max(NoV, 1e-4), roughness, taps)
            for k in range(count):
                taps[k, 0] += s_dominant
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    for k in range(count):
        dx, dy, dz = tap_direction(taps[k, 0], nx, ny, nz, rx, ry, rz)
        p0, p1, p2 = sample_cube_trilinear(pyr, offsets, sizes, taps[k, 1], dx, dy, dz)
        c0 += taps[k, 2] * p0
        c1 += taps[k, 2] * p1
        c2 += taps[k, 2] * p2
    return c0, c1, c2


@njit(**NJIT)
def lut_lookup(lut, NoV, roughness):
    """Bilinear LUT lookup at uv = (NoV, roughness), texel centres at (i + .5)/N, clamped:
    (scale, bias)."""
    fx = NoV * lut.shape[1] - 0.5
    fy = roughness * lut.shape[0] - 0.5
    return bilinear_clamped(lut, fx, fy, 0), bilinear_clamped(lut, fx, fy, 1)


@njit(**NJIT_PARALLEL)
def _shade(pyr, offsets, sizes, lut, normals, views, roughness, method, table):
    count = normals.shape[0]
    out = np.zeros((count, 3))
    for p in prange(count):
        taps = np.empty((max(table.shape[2], 1), 3))
        nx, ny, nz = normals[p, 0], normals[p, 1], normals[p, 2]
        vx, vy, vz = views[p, 0], views[p, 1], views[p, 2]
        c0, c1, c2 = prefiltered(pyr, offsets, sizes, table, method, nx, ny, nz, vx, vy, vz,
                                 roughness[p], taps)
        scale, bias = lut_lookup(lut, max(nx * vx + ny * vy + nz * vz, 1e-4), roughness[p])
        out[p, 0] = c0 * (scale + bias)
        out[p, 1] = c1 * (scale + bias)
        out[p, 2] = c2 * (scale + bias)
    return out


def shade(chain, lut, normals, views, roughness, method="split-sum", table=None):
    """(..., 3) specular radiance with F = 1 at unit normals / views (..., 3) and roughness
    (scalar or (...)): `method` one of METHODS; `table` the multi-tap table (G, G, K, 3)."""
    if method not in METHODS:
        raise ValueError(f"method {method!r}: one of {', '.join(METHODS)}")
    if method == "multitap" and table is None:
        raise ValueError("method 'multitap' needs a table (envbake's: taps=2, 3 or 4)")
    normals = np.asarray(normals, np.float64)
    shape = normals.shape[:-1]
    n = np.ascontiguousarray(normals.reshape(-1, 3))
    v = np.ascontiguousarray(np.broadcast_to(np.asarray(views, np.float64), normals.shape).reshape(-1, 3))
    r = np.ascontiguousarray(np.broadcast_to(np.asarray(roughness, np.float64), shape).ravel())
    pyr, offsets, sizes = pad_pyramid([np.ascontiguousarray(lv[..., :3], np.float32) for lv in chain])
    tab = NO_TABLE if table is None else np.ascontiguousarray(table, np.float64)
    out = _shade(pyr, offsets, sizes, np.ascontiguousarray(lut[..., :2], np.float32), n, v, r,
                 METHODS.index(method), tab)
    return out.reshape(shape + (3,))
