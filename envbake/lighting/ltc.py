"""Linearly transformed cosines for GGX (Heitz, Dupuy, Hill & Neubelt 2016, "Real-Time
Polygonal-Light Shading with Linearly Transformed Cosines"): the fitted tables.

The BRDF lobe with the cosine, for a view V = (sin theta, 0, cos theta) in the shading frame
(n = +Z), is approximated by a clamped cosine D_o(w_o) = max(0, w_o.z)/pi transformed by a 3x3
matrix M:

    +--------------------------------------------------------------------------+
    |  D(w) = D_o(w_o) |det M^-1| / |M^-1 w|^3,      w_o = M^-1 w / |M^-1 w|     |
    |  f(V, w) (n.w)  ~  magnitude * D(w)                                      |
    |  M = [X Y Z] [[m11, 0, m13], [0, m22, 0], [0, 0, 1]]                     |
    +--------------------------------------------------------------------------+

(X, Y, Z) the frame of the lobe's average direction. Per texel the fit minimises the Lp
distance between the BRDF lobe and magnitude * D, estimated with multiple importance
sampling of both on a stratified grid:

    +--------------------------------------------------------------------------+
    |  E(m11, m22, m13) = 1/S sum_k  |f_k - g_k|^p / (p_brdf,k + p_ltc,k)       |
    |                     over S samples of the LTC and S of the BRDF          |
    |  p = 1 + roughness                                                       |
    +--------------------------------------------------------------------------+

by Nelder-Mead, started from the neighbouring texel's solution (isotropic at normal
incidence). Heitz's fit uses p = 3, which weights the lobe's peak; what a polygon integrates
is the lobe's energy, which p = 1 matches, and p = 2 keeps rough lobes' tails in place: on the
200 rectangles of tests/ltc_cases.py this exponent makes every roughness band's error (as a
fraction of the albedo, mean and p95, and energy-weighted) smaller than the published
table's (benchmarks/results.md). BRDF: GGX, height-correlated Smith G2 = 1 / (1 + Lambda(V) + Lambda(L)), cosine
included, F = 1 (the split-sum LUT's). The magnitude (directional albedo) and the Fresnel
term are not fitted: they are the LUT's integrals, scale + bias and bias, on 2^15
visible-normal samples.

Table layout (SPEC.md, Heitz's fit/fitLTC.cpp and three.js): N x N texels, column a holds
perceptual roughness a/(N-1) (alpha = max(roughness^2, MIN_ALPHA)), row t holds
sqrt(1 - NoV) = t/(N-1), row 0 first (normal incidence), theta capped at 1.57 on the last
row; table 1 = (x, y, z, w) of M^-1 / (M^-1)_11 = [[x, 0, z], [0, 1, 0], [y, 0, w]],
table 2 = (magnitude, Fresnel term, 0, the horizon-clipped sphere form factor).
"""
import math

import numpy as np
from numba import njit

from ..config import NJIT
from ..errors import UsageError
from ..threads import for_rows
from ..sphere.sampling import sample_ggx_visible_normal
from .brdf import d_ggx, smith_lambda

MIN_ALPHA = 1e-5            # alpha floor at roughness 0 (Heitz: 0.00001)
MAX_THETA = 1.57            # the last row's view angle (Heitz's grazing limit)
FIT_SAMPLES = 32            # stratified grid side of each strategy in the error
NM_ITERATIONS = 300         # at most, per texel
TOLERANCE = 1e-4            # stop when the simplex's errors agree to this (relative)
POWER_SMOOTH, POWER_ROUGH = 1.0, 2.0   # the error's exponent p = 1 + roughness (see fit_error)
AVERAGE_SAMPLES = 1 << 15   # visible-normal samples of the magnitude, Fresnel term, average dir
DEFAULT_SIZE = 64


# --------------------------------------------------------------------------- the BRDF

@njit(**NJIT)
def ggx_cos(vx, vz, lx, ly, lz, alpha):
    """(f(V, L) (n.L), pdf of L under visible-normal sampling) for V = (vx, 0, vz):
    D(h) G2 / (4 NoV) and G1(V) D(h) / (4 NoV)."""
    if lz <= 0.0 or vz <= 0.0:
        return 0.0, 0.0
    hx, hy, hz = vx + lx, ly, vz + lz
    inv = 1.0 / math.sqrt(hx * hx + hy * hy + hz * hz)
    d = d_ggx(hz * inv, alpha)
    lam_v = smith_lambda(vz, alpha)
    g2 = 1.0 / (1.0 + lam_v + smith_lambda(lz, alpha))
    return d * g2 / (4.0 * vz), d / ((1.0 + lam_v) * 4.0 * vz)


@njit(**NJIT)
def sample_ggx(vx, vz, u1, u2, alpha):
    """A light direction reflected about a visible normal (Heitz 2018)."""
    hx, hy, hz = sample_ggx_visible_normal(vx, 0.0, vz, u1, u2, alpha)
    VoH = vx * hx + vz * hz
    return 2.0 * VoH * hx - vx, 2.0 * VoH * hy, 2.0 * VoH * hz - vz


# --------------------------------------------------------------------------- the LTC

@njit(**NJIT)
def ltc_matrix(frame, m11, m22, m13):
    """M = [X Y Z] [[m11, 0, m13], [0, m22, 0], [0, 0, 1]], frame rows X, Y, Z."""
    M = np.empty((3, 3))
    for r in range(3):
        M[r, 0] = frame[0, r] * m11
        M[r, 1] = frame[1, r] * m22
        M[r, 2] = frame[0, r] * m13 + frame[2, r]
    return M


@njit(**NJIT)
def inverse3(M):
    """(M^-1, |det M^-1|)."""
    a, b, c = M[0, 0], M[0, 1], M[0, 2]
    d, e, f = M[1, 0], M[1, 1], M[1, 2]
    g, h, i = M[2, 0], M[2, 1], M[2, 2]
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    inv = np.empty((3, 3))
    inv[0, 0] = (e * i - f * h) / det
    inv[0, 1] = (c * h - b * i) / det
    inv[0, 2] = (b * f - c * e) / det
    inv[1, 0] = (f * g - d * i) / det
    inv[1, 1] = (a * i - c * g) / det
    inv[1, 2] = (c * d - a * f) / det
    inv[2, 0] = (d * h - e * g) / det
    inv[2, 1] = (b * g - a * h) / det
    inv[2, 2] = (a * e - b * d) / det
    return inv, 1.0 / abs(det)


@njit(**NJIT)
def ltc_density(Minv, det_Minv, x, y, z):
    """D(w) = D_o(w_o) |det M^-1| / |M^-1 w|^3 for a unit w."""
    ox = Minv[0, 0] * x + Minv[0, 1] * y + Minv[0, 2] * z
    oy = Minv[1, 0] * x + Minv[1, 1] * y + Minv[1, 2] * z
    oz = Minv[2, 0] * x + Minv[2, 1] * y + Minv[2, 2] * z
    length = math.sqrt(ox * ox + oy * oy + oz * oz)
    if oz <= 0.0:
        return 0.0
    return (oz / length) / math.pi * det_Minv / (length * length * length)


@njit(**NJIT)
def ltc_sample(M, u1, u2):
    """M w_o / |M w_o| for w_o from the clamped cosine."""
    ct = math.sqrt(u1)
    st = math.sqrt(max(0.0, 1.0 - u1))
    phi = 2.0 * math.pi * u2
    ox, oy, oz = st * math.cos(phi), st * math.sin(phi), ct
    x = M[0, 0] * ox + M[0, 1] * oy + M[0, 2] * oz
    y = M[1, 0] * ox + M[1, 1] * oy + M[1, 2] * oz
    z = M[2, 0] * ox + M[2, 1] * oy + M[2, 2] * oz
    inv = 1.0 / math.sqrt(x * x + y * y + z * z)
    return x * inv, y * inv, z * inv


@njit(**NJIT)
def cosine_samples(samples):
    """The clamped cosine's samples w_o on a stratified grid, (samples^2, 3)."""
    out = np.empty((samples * samples, 3))
    for j in range(samples):
        for i in range(samples):
            u1 = (i + 0.5) / samples
            phi = 2.0 * math.pi * (j + 0.5) / samples
            st = math.sqrt(max(0.0, 1.0 - u1))
            out[j * samples + i] = st * math.cos(phi), st * math.sin(phi), math.sqrt(u1)
    return out


@njit(**NJIT)
def brdf_samples(vx, vz, alpha, samples):
    """The BRDF's samples on a stratified grid: directions (S, 3), f (n.L) and pdf (S,)."""
    count = samples * samples
    dirs = np.empty((count, 3))
    f = np.empty(count)
    p = np.empty(count)
    for j in range(samples):
        for i in range(samples):
            k = j * samples + i
            lx, ly, lz = sample_ggx(vx, vz, (i + 0.5) / samples, (j + 0.5) / samples, alpha)
            dirs[k] = lx, ly, lz
            f[k], p[k] = ggx_cos(vx, vz, lx, ly, lz, alpha)
    return dirs, f, p


@njit(**NJIT)
def fit_error(params, frame, isotropic, vx, vz, alpha, magnitude, power, cos_dirs, b_dirs, b_f,
              b_p):
    """Heitz's L3 error with multiple importance sampling (see the module docstring): the
    LTC's samples M w_o and the BRDF's (both precomputed where they do not depend on M)."""
    m11 = max(params[0], 1e-7)
    m22 = m11 if isotropic else max(params[1], 1e-7)
    m13 = 0.0 if isotropic else params[2]
    M = ltc_matrix(frame, m11, m22, m13)
    Minv, det_Minv = inverse3(M)
    error = 0.0
    for k in range(cos_dirs.shape[0]):
        ox, oy, oz = cos_dirs[k, 0], cos_dirs[k, 1], cos_dirs[k, 2]
        x = M[0, 0] * ox + M[0, 1] * oy + M[0, 2] * oz
        y = M[1, 0] * ox + M[1, 1] * oy + M[1, 2] * oz
        z = M[2, 0] * ox + M[2, 1] * oy + M[2, 2] * oz
        inv = 1.0 / math.sqrt(x * x + y * y + z * z)
        x, y, z = x * inv, y * inv, z * inv
        f, p_brdf = ggx_cos(vx, vz, x, y, z, alpha)
        d = ltc_density(Minv, det_Minv, x, y, z)
        if p_brdf + d > 0.0:
            error += abs(f - magnitude * d) ** power / (p_brdf + d)
        d = ltc_density(Minv, det_Minv, b_dirs[k, 0], b_dirs[k, 1], b_dirs[k, 2])
        if b_p[k] + d > 0.0:
            error += abs(b_f[k] - magnitude * d) ** power / (b_p[k] + d)
    return error / cos_dirs.shape[0]


@njit(**NJIT)
def nelder_mead(start, step, frame, isotropic, vx, vz, alpha, magnitude, power, cos_dirs, b_dirs,
                b_f, b_p, iterations, tolerance):
    """Minimise fit_error from `start`: a simplex of start and start + step[d] along each
    axis; reflection 1, expansion 2, contraction 1/2, shrink 1/2; until the simplex's values
    differ by less than `tolerance` (relative) or after `iterations`."""
    n = 3
    simplex = np.empty((n + 1, n))
    values = np.empty(n + 1)
    for k in range(n + 1):
        for d in range(n):
            simplex[k, d] = start[d]
        if k > 0:
            simplex[k, k - 1] += step[k - 1]
        values[k] = fit_error(simplex[k], frame, isotropic, vx, vz, alpha, magnitude, power, cos_dirs,
                              b_dirs, b_f, b_p)
    for _ in range(iterations):
        order = np.argsort(values)
        simplex = simplex[order]
        values = values[order]
        if values[n] - values[0] <= tolerance * abs(values[0]):
            break
        centroid = np.zeros(n)
        for k in range(n):
            centroid += simplex[k]
        centroid /= n
        reflected = centroid + (centroid - simplex[n])
        f_r = fit_error(reflected, frame, isotropic, vx, vz, alpha, magnitude, power, cos_dirs, b_dirs,
                        b_f, b_p)
        if f_r < values[0]:
            expanded = centroid + 2.0 * (centroid - simplex[n])
            f_e = fit_error(expanded, frame, isotropic, vx, vz, alpha, magnitude, power, cos_dirs,
                            b_dirs, b_f, b_p)
            if f_e < f_r:
                simplex[n], values[n] = expanded, f_e
            else:
                simplex[n], values[n] = reflected, f_r
        elif f_r < values[n - 1]:
            simplex[n], values[n] = reflected, f_r
        else:
            contracted = centroid + 0.5 * (simplex[n] - centroid)
            f_c = fit_error(contracted, frame, isotropic, vx, vz, alpha, magnitude, power, cos_dirs,
                            b_dirs, b_f, b_p)
            if f_c < values[n]:
                simplex[n], values[n] = contracted, f_c
            else:
                for k in range(1, n + 1):
                    simplex[k] = simplex[0] + 0.5 * (simplex[k] - simplex[0])
                    values[k] = fit_error(simplex[k], frame, isotropic, vx, vz, alpha, magnitude,
                                          power, cos_dirs, b_dirs, b_f, b_p)
    best = np.argmin(values)
    return simplex[best].copy()


# --------------------------------------------------------------------------- averages

@njit(**NJIT)
def lobe_averages(vx, vz, alpha, disc_u1, disc_u2):
    """(magnitude, Fresnel term, average direction x, z): the integrals of f (n.L),
    f (n.L) (1 - V.H)^5 and f (n.L) L over visible-normal samples (weights G2/G1)."""
    norm = 0.0
    fresnel = 0.0
    ax = 0.0
    az = 0.0
    count = disc_u1.shape[0]
    for k in range(count):
        hx, hy, hz = sample_ggx_visible_normal(vx, 0.0, vz, disc_u1[k], disc_u2[k], alpha)
        VoH = vx * hx + vz * hz
        lx, lz = 2.0 * VoH * hx - vx, 2.0 * VoH * hz - vz
        if lz <= 0.0 or VoH <= 0.0:
            continue
        lam_v = smith_lambda(vz, alpha)
        w = (1.0 + lam_v) / (1.0 + lam_v + smith_lambda(lz, alpha))          # G2 / G1
        norm += w
        x = 1.0 - VoH
        fresnel += w * x * x * x * x * x
        ax += w * lx
        az += w * lz
    return norm / count, fresnel / count, ax, az


# --------------------------------------------------------------------------- the table

@njit(**NJIT)
def _texel(size, a, t):
    """(alpha, vx, vz) of texel (column a, row t)."""
    roughness = a / (size - 1)
    alpha = max(roughness * roughness, MIN_ALPHA)
    x = t / (size - 1)
    theta = min(MAX_THETA, math.acos(1.0 - x * x))
    return alpha, math.sin(theta), math.cos(theta)


@njit(**NJIT)
def _frame_of(ax, az):
    """Rows X, Y, Z of the frame around the average direction (ax, 0, az)."""
    inv = 1.0 / math.sqrt(ax * ax + az * az)
    lx, lz = ax * inv, az * inv
    frame = np.zeros((3, 3))
    frame[0, 0], frame[0, 2] = lz, -lx       # X = (L.z, 0, -L.x)
    frame[1, 1] = 1.0                        # Y = (0, 1, 0)
    frame[2, 0], frame[2, 2] = lx, lz        # Z = L
    return frame


@njit(**NJIT)
def _fit_texel(size, a, t, start, isotropic, averages, samples, iterations):
    alpha, vx, vz = _texel(size, a, t)
    magnitude, _, ax, az = averages[a, t]
    frame = np.eye(3) if isotropic else _frame_of(ax, az)
    b_dirs, b_f, b_p = brdf_samples(vx, vz, alpha, samples)
    # steps of 5% of the start (the lobe's scale spans 1e-5 .. 1)
    scale = max(abs(start[0]), abs(start[1]), 1e-6)
    step = np.array([0.05 * max(abs(start[0]), 1e-6), 0.05 * max(abs(start[1]), 1e-6),
                     0.05 * max(abs(start[2]), scale)])
    roughness = a / (size - 1)
    power = POWER_SMOOTH + (POWER_ROUGH - POWER_SMOOTH) * roughness
    best = nelder_mead(start, step, frame, isotropic, vx, vz, alpha, magnitude, power,
                       cosine_samples(samples), b_dirs, b_f, b_p, iterations, TOLERANCE)
    m11 = max(best[0], 1e-7)
    m22 = m11 if isotropic else max(best[1], 1e-7)
    m13 = 0.0 if isotropic else best[2]
    params = np.array([m11, m22, m13])
    return params, ltc_matrix(frame, m11, m22, m13)


@njit(**NJIT)
def _fit_columns(col0, col1, size, first, averages, samples, iterations, matrices):
    """Columns col0 .. col1 - 1, each from its row 0 (fitted before, `first`), row after row,
    each texel started from the one above; columns are independent, so threads do not change
    a bit."""
    for a in range(col0, col1):
        params = first[a, 0].copy()
        matrices[a, 0] = first[a, 1:4]
        for t in range(1, size):
            params, M = _fit_texel(size, a, t, params, False, averages, samples, iterations)
            matrices[a, t] = M


@njit(**NJIT)
def _averages(col0, col1, size, disc_u1, disc_u2, out):
    for a in range(col0, col1):
        for t in range(size):
            alpha, vx, vz = _texel(size, a, t)
            out[a, t, 0], out[a, t, 1], out[a, t, 2], out[a, t, 3] = lobe_averages(
                vx, vz, alpha, disc_u1, disc_u2)


def _disc(count):
    """A Fibonacci lattice on the unit square (deterministic, low discrepancy)."""
    k = np.arange(count)
    return (k + 0.5) / count, (k * 0.6180339887498949) % 1.0


def fit_matrices(size=DEFAULT_SIZE, samples=FIT_SAMPLES, iterations=NM_ITERATIONS):
    """(matrices (size, size, 3, 3) indexed [a, t], averages (size, size, 4)): the fitted M
    of every texel and its magnitude, Fresnel term and average direction."""
    averages = np.empty((size, size, 4))
    for_rows(_averages, size, size, *_disc(AVERAGE_SAMPLES), averages)
    first = np.zeros((size, 4, 3))          # per column: params, then the 3 rows of M
    params = np.array([1.0, 1.0, 0.0])
    for a in range(size - 1, -1, -1):       # row 0 from the roughest column down (isotropic)
        params, M = _fit_texel(size, a, 0, params, True, averages, samples, iterations)
        first[a, 0] = params
        first[a, 1:4] = M
    matrices = np.zeros((size, size, 3, 3))
    for_rows(_fit_columns, size, size, first, averages, samples, iterations, matrices)
    return matrices, averages


# --------------------------------------------------------------------------- sphere table

def _ihemi(w, s):
    """Projected solid angle of a spherical cap of angular radius s whose axis makes angle w
    with the normal, clipped to the horizon (Snyder 1996, as Heitz's fit/fitLTC.cpp)."""
    g = np.arcsin(np.clip(np.cos(s) / np.maximum(np.sin(w), 1e-300), -1, 1))
    sins2 = np.sin(s) ** 2
    G = -2.0 * np.sin(w) * np.cos(s) * np.cos(g) + math.pi / 2 - g + np.sin(g) * np.cos(g)
    H = np.cos(w) * (np.cos(g) * np.sqrt(np.maximum(sins2 - np.cos(g) ** 2, 0))
                     + sins2 * np.arcsin(np.clip(np.cos(g) / np.maximum(np.sin(s), 1e-300), -1, 1)))
    full = math.pi * np.cos(w) * sins2
    return np.where(w <= math.pi / 2 - s, full,
                    np.where(w < math.pi / 2, full + G - H,
                             np.where(w < math.pi / 2 + s, G + H, 0.0)))


def sphere_table(size):
    """(size, size): at column i, z = 2 i/(N-1) - 1 (cosine of the sphere's elevation), row
    j, |F| = j/(N-1) (sin^2 of its angular radius): the horizon-clipped form factor divided
    by |F|, which a shader multiplies back (Heitz's genSphereTab)."""
    z = 2.0 * np.arange(size) / (size - 1) - 1.0
    length = np.arange(size) / (size - 1)
    Z, Lg = np.meshgrid(z, length)
    sigma = np.arcsin(np.sqrt(Lg))
    omega = np.arccos(Z)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = _ihemi(omega, sigma) / (math.pi * Lg)
    return np.where(Lg > 0, value, np.maximum(Z, 0.0))


def pack_tables(matrices, averages, size):
    """(table 1, table 2), each (size, size, 4) float32 indexed [row t, column a]."""
    t1 = np.zeros((size, size, 4), np.float32)
    t2 = np.zeros((size, size, 4), np.float32)
    sphere = sphere_table(size)
    for a in range(size):
        for t in range(size):
            M = matrices[a, t].copy()
            M[0, 1] = M[1, 0] = M[1, 2] = M[2, 1] = 0.0      # the couplings an isotropic lobe lacks
            Minv = np.linalg.inv(M)
            Minv /= Minv[1, 1]
            t1[t, a] = (Minv[0, 0], Minv[2, 0], Minv[0, 2], Minv[2, 2])
            t2[t, a] = (averages[a, t, 0], averages[a, t, 1], 0.0, sphere[t, a])
    return t1, t2


def ltc_tables(size=DEFAULT_SIZE, samples=FIT_SAMPLES, iterations=NM_ITERATIONS):
    """The two LTC tables for GGX (module docstring), (size, size, 4) float32 each, row 0
    first: byte-identical for any thread count."""
    if not 2 <= size <= 1024:
        raise UsageError(f"--size {size} is out of range 2..1024 (64 is the table shaders expect)")
    matrices, averages = fit_matrices(size, samples, iterations)
    return pack_tables(matrices, averages, size)
