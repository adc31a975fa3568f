"""Multi-tap lookups of a prefiltered chain: K weighted taps whose sum follows GGX's true lobe,
stretched and leaning towards n at grazing view, where one lookup at r cannot.

The true lobe, with F = 1 and height-correlated Smith (Heitz 2014), normalised by its
integral DFG1 (the LUT's scale + bias):

    +--------------------------------------------------------------------------+
    |  g(l) = D(h) V(v, l) (n.l) / DFG1,   V = G2 / (4 n.v n.l),   h = |v + l|   |
    |  DFG1 = integral of D(h) V(v, l) (n.l) dl                                 |
    +--------------------------------------------------------------------------+

What one tap of the chain sees (README's P(r), at lod between levels i and i+1, as a GPU
blends them; level i holds roughness i/(L-1), alpha_i = roughness^2):

    +--------------------------------------------------------------------------+
    |  K_lod(d, l) = (1 - t) k_i(d, l) + t k_(i+1)(d, l),   i = floor(lod), t   |
    |  k_i(d, l) = D_alpha_i(|d + l|) (d.l)+ / integral of D_alpha_i (d.l)+ dl   |
    +--------------------------------------------------------------------------+

A tap k is (s_k, lod_k, w_k): direction d_k = normalize(mix(n, r, s_k)) (Frostbite's
dominant direction, Lagarde & de Rousiers 2014, is one tap with s = (1 - a)(sqrt(1 - a) + a)),
and the lookup is

    L(n, v) = sum_k w_k P(d_k, lod_k) DFG1,     sum_k w_k = 1

The fit (fit_cell) minimises, per (n.v, roughness) node, a norm over the sphere of
sum_k w_k K_lod_k(d_k, l) - g(l): L1 from roughness L1_FROM up (iteratively reweighted least
squares; a lookup's share of level 0 is a delta, which costs its whole mass), L2 below it
(measured on the photographed HDRIs, L1 leans the taps too far towards n for narrow lobes at
grazing view, L2 does not). Nelder-Mead moves the K (s, lod) pairs, the weights (sum 1, none
negative) come from constrained least squares inside, the integral from a fixed mixture
quadrature (points drawn from g, from a wider lobe about r and uniformly; Hammersley, so
deterministic). Each row of the table is fitted from grazing up to n.v = 1, each node from its
neighbour along n.v and from the same node one roughness row down (fresh starts, K - 1 taps
plus one, only at grazing), and each node's taps are put in one order (canonical), so that
the tables are smooth and a shader can interpolate them.

The norm is not the error a user sees. tools/fit_multitap.py measures every node on synthetic
validation environments (tools/multitap_validation.py) and keeps its fit only where it beats
the dominant direction there with a margin; elsewhere the node holds the dominant direction
(dominant_nodes, assemble). The stored tables hold s relative to Frostbite's mix factor,
ds = s - (1 - a)(sqrt(1 - a) + a) (relative), so that such a node, and a pixel between two of
them, reads exactly the dominant lookup.
"""
import json
import math
from importlib import resources

import numpy as np
from numba import njit

from ..config import NJIT
from ..errors import UsageError
from ..sphere.sampling import hammersley
from .brdf import d_ggx

ALPHA_FLOOR = 0.004            # the narrowest lobe the quadrature resolves (g is taken at it below)
TAP_COUNTS = (2, 3, 4)
GRID = 16                      # cells along n.v and along roughness, nodes at i/(GRID - 1)
NOV_MIN = 0.02                 # the n.v = 0 column is fitted at this n.v
L1_FROM = 0.3                  # the fit's norm: L2 below this roughness, L1 from it
IRLS = 4                       # reweighting rounds for L1
LEVELS = 6                     # the chain the tables are fitted for (envbake's default)
POINTS = (768, 512, 256)       # quadrature: from g, from the wide lobe about r, uniform
S_LOW, S_HIGH = -0.2, 1.2      # the range of a tap's mix factor s
TABLE_FILE = "multitap_k{K}.json"   # in lighting/tables/, written by tools/fit_multitap.py


# --------------------------------------------------------------------------- kernels

def _ggx_d(c, alpha):
    """GGX D at cos(theta_h) = c, on arrays (brdf.d_ggx is the scalar kernel)."""
    a2 = alpha * alpha
    return a2 / (math.pi * (c * c * (a2 - 1.0) + 1.0) ** 2)


def lobe_normaliser(alpha):
    """Integral over the sphere of D_alpha(|r + l|) (r.l)+ dl, by a 1-D quadrature over the
    angle between r and h (l = 2 (h.r) h - r, dl = 4 (h.r) dh)."""
    x = (np.arange(200000) + 0.5) / 200000
    theta = 0.25 * math.pi * x * x                       # dense near h = r
    dtheta = 0.5 * math.pi * x / 200000
    c = np.cos(theta)
    d = _ggx_d(c, alpha)
    return float(np.sum(d * (2 * c * c - 1) * 4 * c * 2 * math.pi * np.sin(theta) * dtheta))


def level_alphas(levels):
    """alpha of each level of an L-level chain, level 0 (a delta) as a lobe of ALPHA_FLOOR."""
    r = np.arange(levels) / max(levels - 1, 1)
    alphas = r * r
    alphas[0] = ALPHA_FLOOR
    return alphas


@njit(**NJIT)
def _level_kernel(alpha, norm, dx, dy, dz, lx, ly, lz):
    dl = dx * lx + dy * ly + dz * lz
    if dl <= 0.0:
        return 0.0
    hx, hy, hz = dx + lx, dy + ly, dz + lz
    NoH = (dx * hx + dy * hy + dz * hz) / math.sqrt(hx * hx + hy * hy + hz * hz)
    return d_ggx(NoH, alpha) * dl / norm


@njit(**NJIT)
def tap_kernel(alphas, norms, lod, dx, dy, dz, lx, ly, lz, with_level0):
    """K_lod(d, l): the chain's kernel at a fractional lod, blended as trilinear filtering
    does; level 0's part (a delta at d, of mass spike_mass(lod)) as a lobe of ALPHA_FLOOR,
    or left out (with_level0 False: the L1 fit counts its mass exactly)."""
    top = alphas.shape[0] - 1
    lod = min(max(lod, 0.0), float(top))
    i = min(int(lod), top - 1) if top > 0 else 0
    t = lod - i
    k = 0.0
    if i > 0 or with_level0:
        k = (1.0 - t) * _level_kernel(alphas[i], norms[i], dx, dy, dz, lx, ly, lz)
    if t > 0.0:
        k += t * _level_kernel(alphas[i + 1], norms[i + 1], dx, dy, dz, lx, ly, lz)
    return k


@njit(**NJIT)
def spike_mass(lod):
    """The weight of level 0 (the environment itself, a delta as a lobe) in a lookup at lod."""
    return max(1.0 - max(lod, 0.0), 0.0)


@njit(**NJIT)
def tap_direction(s, nx, ny, nz, rx, ry, rz):
    """normalize(mix(n, r, s))."""
    x = nx + s * (rx - nx)
    y = ny + s * (ry - ny)
    z = nz + s * (rz - nz)
    inv = 1.0 / math.sqrt(max(x * x + y * y + z * z, 1e-30))
    return x * inv, y * inv, z * inv


def dominant_mix(alpha):
    """Frostbite's lerp factor from n to r (Lagarde & de Rousiers 2014, listing 22)."""
    return (1.0 - alpha) * (math.sqrt(1.0 - alpha) + alpha)


# --------------------------------------------------------------------------- the quadrature

@njit(**NJIT)
def _hammersley(count, offset):
    """count Hammersley points (sphere/sampling.py), the second coordinate shifted by offset."""
    u1 = np.empty(count)
    u2 = np.empty(count)
    for i in range(count):
        u1[i], u2[i] = hammersley(i, count)
        u2[i] = (u2[i] + offset) % 1.0
    return u1, u2


def _frame(axis):
    """Two unit vectors completing `axis` to a right-handed frame."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t = np.cross(helper, axis)
    t /= np.linalg.norm(t)
    return t, np.cross(axis, t)


def _ggx_reflections(axis, view, alpha, count, offset):
    """Directions l = reflect(-view, h), h ~ D(h)(axis.h) about `axis` (their density over
    l is _ggx_density)."""
    u1, u2 = _hammersley(count, offset)
    a2 = alpha * alpha
    cos_t = np.sqrt((1 - u1) / (1 + (a2 - 1) * u1))
    sin_t = np.sqrt(np.maximum(1 - cos_t * cos_t, 0))
    phi = 2 * math.pi * u2
    t, b = _frame(axis)
    h = (np.cos(phi) * sin_t)[:, None] * t + (np.sin(phi) * sin_t)[:, None] * b + cos_t[:, None] * axis
    return 2 * (h @ view)[:, None] * h - view


def _ggx_density(axis, view, alpha, l):
    h = l + view
    h /= np.maximum(np.linalg.norm(h, axis=1), 1e-30)[:, None]
    c = np.clip(h @ axis, 0, 1)
    return _ggx_d(c, alpha) * c / (4 * np.maximum(np.abs(h @ view), 1e-12))


def quadrature(NoV, alpha):
    """(points (M, 3), weights (M,), g at the points) for the cell, in the frame n = +Z,
    v = (sin, 0, cos): a fixed mixture of points from the true lobe, from a wider lobe about
    r and from the uniform sphere, each weighted by 1 / (M mixture density)."""
    n = np.array([0.0, 0.0, 1.0])
    sin_v = math.sqrt(max(1 - NoV * NoV, 0))
    v = np.array([sin_v, 0.0, NoV])
    r = np.array([-sin_v, 0.0, NoV])
    wide = min(1.0, 1.5 * max(alpha, 0.05))
    ma, mb, mc = (2 * m for m in POINTS) if alpha < L1_FROM ** 2 else POINTS
    la = _ggx_reflections(n, v, max(alpha, ALPHA_FLOOR), ma, 0.0)
    lb = _ggx_reflections(r, r, wide, mb, 0.37)
    u1, u2 = _hammersley(mc, 0.71)
    z = 1 - 2 * u1
    s = np.sqrt(np.maximum(1 - z * z, 0))
    lc = np.stack([s * np.cos(2 * math.pi * u2), s * np.sin(2 * math.pi * u2), z], axis=1)
    points = np.concatenate([la, lb, lc])
    points /= np.linalg.norm(points, axis=1)[:, None]
    mixture = (ma * _ggx_density(n, v, max(alpha, ALPHA_FLOOR), points)
               + mb * _ggx_density(r, r, wide, points) + mc / (4 * math.pi))
    weights = 1.0 / mixture
    g = _true_lobe(points, NoV, sin_v, alpha)
    g /= np.sum(g * weights)
    return np.ascontiguousarray(points), weights, g


def _true_lobe(points, NoV, sin_v, alpha):
    """D(h) V(v, l) (n.l) at the points (n = +Z, v = (sin_v, 0, NoV)), 0 below the horizon."""
    NoL = points[:, 2]
    h = points + np.array([sin_v, 0.0, NoV])
    h /= np.maximum(np.linalg.norm(h, axis=1), 1e-30)[:, None]
    a = max(alpha, ALPHA_FLOOR)
    a2 = a * a
    d = _ggx_d(h[:, 2], a)
    nl = np.maximum(NoL, 0)
    vis = 0.5 / (nl * np.sqrt(NoV * NoV * (1 - a2) + a2) + NoV * np.sqrt(nl * nl * (1 - a2) + a2))
    return np.where(NoL > 0, d * vis * nl, 0.0)


# --------------------------------------------------------------------------- the fit

@njit(**NJIT)
def _solve(G, b):
    """G x = b by Gaussian elimination with partial pivoting (G is at most 5 x 5)."""
    n = b.shape[0]
    G = G.copy()
    x = b.copy()
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(G[r, c]) > abs(G[p, c]):
                p = r
        if p != c:
            for k in range(n):
                G[c, k], G[p, k] = G[p, k], G[c, k]
            x[c], x[p] = x[p], x[c]
        for r in range(c + 1, n):
            f = G[r, c] / G[c, c]
            for k in range(c, n):
                G[r, k] -= f * G[c, k]
            x[r] -= f * x[c]
    for c in range(n - 1, -1, -1):
        acc = x[c]
        for k in range(c + 1, n):
            acc -= G[c, k] * x[k]
        x[c] = acc / G[c, c]
    return x


@njit(**NJIT)
def _constrained_least_squares(A, g, weights, K, w, spikes):
    """The weights w (sum 1, none negative) minimising sum_m weights_m (A w - g)_m^2 +
    sum_k spikes_k w_k."""
    M = A.shape[0]
    # normal equations; the weights: sum 1 (a Lagrange multiplier), none negative (active set:
    # the most negative weight leaves until none is)
    N = np.zeros((K, K))
    c = np.zeros(K)
    for m in range(M):
        q = weights[m]
        for j in range(K):
            c[j] += q * A[m, j] * g[m]
            for k in range(K):
                N[j, k] += q * A[m, j] * A[m, k]
    for j in range(K):
        c[j] -= 0.5 * spikes[j]
    scale = 1e-300
    for j in range(K):
        scale = max(scale, N[j, j])
    active = np.ones(K, np.bool_)
    for _ in range(K):
        count = 0
        for j in range(K):
            if active[j]:
                count += 1
        G = np.zeros((count + 1, count + 1))
        b = np.zeros(count + 1)
        rows = np.empty(count, np.int64)
        p = 0
        for j in range(K):
            if active[j]:
                rows[p] = j
                p += 1
        for a in range(count):
            for e in range(count):
                G[a, e] = N[rows[a], rows[e]]
            G[a, a] += 1e-9 * scale
            G[a, count] = 1.0
            G[count, a] = 1.0
            b[a] = c[rows[a]]
        b[count] = 1.0
        x = _solve(G, b)
        for j in range(K):
            w[j] = 0.0
        worst = -1
        for a in range(count):
            w[rows[a]] = x[a]
            if x[a] < 0.0 and (worst < 0 or x[a] < w[worst]):
                worst = rows[a]
        if worst < 0 or count == 1:
            break
        active[worst] = False
    for j in range(K):
        w[j] = max(w[j], 0.0)


@njit(**NJIT)
def _weights_and_error(params, K, points, weights, g, alphas, norms, NoV, norm, A, w):
    """Given the taps' (s, lod) in params, the weights (sum 1) minimising the quadrature's
    error (norm 1: L1, 2: L2), written to w; returns that error."""
    sin_v = math.sqrt(max(1.0 - NoV * NoV, 0.0))
    rx, ry, rz = -sin_v, 0.0, NoV
    M = points.shape[0]
    for k in range(K):
        s = params[2 * k]
        lod = params[2 * k + 1]
        dx, dy, dz = tap_direction(s, 0.0, 0.0, 1.0, rx, ry, rz)
        for m in range(M):
            A[m, k] = tap_kernel(alphas, norms, lod, dx, dy, dz, points[m, 0], points[m, 1],
                                 points[m, 2], norm == 2)
    # level 0's deltas: in L1 each costs its mass (nothing smooth cancels a delta); in L2 they
    # are lobes of ALPHA_FLOOR in the kernel
    spikes = np.zeros(K)
    for k in range(K):
        spikes[k] = spike_mass(params[2 * k + 1]) if norm == 1 else 0.0
    _constrained_least_squares(A, g, weights, K, w, spikes)
    # L1 (norm 1), by iteratively reweighted least squares, or L2 (norm 2)
    q = weights.copy()
    for _ in range(IRLS if norm == 1 else 0):
        big = 0.0
        for m in range(M):
            big = max(big, g[m])
        for m in range(M):
            e = -g[m]
            for k in range(K):
                e += w[k] * A[m, k]
            q[m] = weights[m] / (abs(e) + 1e-3 * big)
        _constrained_least_squares(A, g, q, K, w, spikes)
    err = 0.0
    for m in range(M):
        e = -g[m]
        for k in range(K):
            e += w[k] * A[m, k]
        err += weights[m] * (abs(e) if norm == 1 else e * e)
    for k in range(K):
        err += spikes[k] * w[k]
    # taps outside the table's ranges cost what they would break
    penalty = 0.0
    top = alphas.shape[0] - 1.0
    for k in range(K):
        s = params[2 * k]
        lod = params[2 * k + 1]
        penalty += max(S_LOW - s, 0.0) + max(s - S_HIGH, 0.0) + max(-lod, 0.0) + max(lod - top, 0.0)
    return err * (1.0 + 10.0 * penalty) + penalty


@njit(**NJIT)
def _nelder_mead(start, step, K, points, weights, g, alphas, norms, NoV, norm, iterations):
    n = 2 * K
    M = points.shape[0]
    A = np.empty((M, K))
    w = np.empty(K)
    simplex = np.empty((n + 1, n))
    values = np.empty(n + 1)
    for i in range(n + 1):
        simplex[i] = start
        if i > 0:
            simplex[i, i - 1] += step[i - 1]
        values[i] = _weights_and_error(simplex[i], K, points, weights, g, alphas, norms, NoV, norm, A, w)
    for _ in range(iterations):
        order = np.argsort(values)
        simplex = simplex[order]
        values = values[order]
        if values[n] - values[0] <= 1e-7 * abs(values[0]) + 1e-14:
            break
        centroid = np.zeros(n)
        for i in range(n):
            centroid += simplex[i]
        centroid /= n
        reflected = centroid + (centroid - simplex[n])
        fr = _weights_and_error(reflected, K, points, weights, g, alphas, norms, NoV, norm, A, w)
        if fr < values[0]:
            expanded = centroid + 2.0 * (centroid - simplex[n])
            fe = _weights_and_error(expanded, K, points, weights, g, alphas, norms, NoV, norm, A, w)
            if fe < fr:
                simplex[n] = expanded
                values[n] = fe
            else:
                simplex[n] = reflected
                values[n] = fr
        elif fr < values[n - 1]:
            simplex[n] = reflected
            values[n] = fr
        else:
            contracted = centroid + 0.5 * (simplex[n] - centroid)
            fc = _weights_and_error(contracted, K, points, weights, g, alphas, norms, NoV, norm, A, w)
            if fc < values[n]:
                simplex[n] = contracted
                values[n] = fc
            else:
                for i in range(1, n + 1):
                    simplex[i] = simplex[0] + 0.5 * (simplex[i] - simplex[0])
                    values[i] = _weights_and_error(simplex[i], K, points, weights, g, alphas, norms,
                                                   NoV, norm, A, w)
    best = np.argmin(values)
    err = _weights_and_error(simplex[best], K, points, weights, g, alphas, norms, NoV, norm, A, w)
    return simplex[best].copy(), w.copy(), err


def _chain(levels):
    alphas = level_alphas(levels)
    return alphas, np.array([lobe_normaliser(a) for a in alphas])


def _norm(roughness):
    return 1 if roughness >= L1_FROM else 2


def _objective(params, K, quad, chain, NoV, norm):
    points, weights, g = quad
    w = np.empty(K)
    err = _weights_and_error(np.asarray(params, np.float64), K, points, weights, g, *chain, NoV,
                             norm, np.empty((points.shape[0], K)), w)
    return err, w


def _minimise(start, K, quad, chain, NoV, norm):
    """Nelder-Mead from `start` (2K values), restarted from its answer while it improves:
    (params, weights, error)."""
    points, weights, g = quad
    step = np.array([0.08, 0.3] * K)
    best = None
    for _restart in range(2):
        params, w, err = _nelder_mead(np.asarray(start, np.float64), step, K, points, weights, g,
                                      *chain, NoV, norm, 1500)
        if best is not None and err >= best[2] * (1 - 1e-6):
            break
        best = (params, w, err)
        start, step = params, step * 0.5
    return best


def fit_cell(NoV, roughness, starts=(), levels=LEVELS, chain=None, counts=TAP_COUNTS, fresh=True):
    """{K: taps (K, 3) rows (s, lod, w)} for one cell, and {K: error}, for K = 1 and `counts`.
    Each K is minimised from every start given (neighbouring cells' solutions, dicts like the
    result) and, with `fresh`, from the K - 1 taps plus a new tap at a few places; a fresh
    start wins only when it is 5% better, so that the table stays smooth."""
    chain = chain or _chain(levels)
    alpha = roughness * roughness
    quad = quadrature(NoV, alpha)
    norm = _norm(roughness)
    lod0 = roughness * (levels - 1)
    taps, errors = {}, {}
    top = levels - 1.0
    for K in range(1, max(counts) + 1):
        near = [_minimise(st[K][:, :2].ravel(), K, quad, chain, NoV, norm) for st in starts if K in st]
        best = min(near, key=lambda r: r[2]) if near else None
        if fresh or best is None:
            if K == 1:
                candidates = [[dominant_mix(alpha), lod0], [1.0, lod0]]
            else:
                prev = taps[K - 1][:, :2].ravel().tolist()
                lod1 = taps[1][0, 1]
                s1 = taps[1][0, 0]
                candidates = ([prev + [s, min(max(lod1 + d, 0.0), top)] for s in (0.0, 0.5, 1.0)
                               for d in (-1.5, 1.5)]
                              + [prev + [s1 + ds, min(max(lod1 + d, 0.0), top)]
                                 for ds in (-0.15, -0.05, 0.05) for d in (0.0, 0.5)])
            scored = min((_objective(c, K, quad, chain, NoV, norm)[0], k) for k, c in enumerate(candidates))
            result = _minimise(candidates[scored[1]], K, quad, chain, NoV, norm)
            if best is None or result[2] < 0.95 * best[2]:
                best = result
        params, w, err = best
        taps[K] = np.stack([params[0::2], params[1::2], w], axis=1)
        errors[K] = err
    return {K: taps[K] for K in (1, *counts)}, {K: errors[K] for K in (1, *counts)}


def single_tap_error(NoV, roughness, s, levels=LEVELS, chain=None):
    """The fit's error of one tap at mix factor s and lod = roughness (L - 1): split-sum
    (s = 1) or dominant (s = dominant_mix)."""
    chain = chain or _chain(levels)
    quad = quadrature(NoV, roughness * roughness)
    return _objective([s, roughness * (levels - 1)], 1, quad, chain, NoV, _norm(roughness))[0]


def grid_axes(grid=GRID):
    """(n.v nodes, roughness nodes) of the table: i/(grid - 1), n.v = 0 fitted at NOV_MIN."""
    nodes = np.arange(grid) / (grid - 1)
    return np.maximum(nodes, NOV_MIN), nodes


def fit_row(roughness, previous=None, levels=LEVELS, grid=GRID, chain=None, counts=TAP_COUNTS):
    """One roughness row of the tables: a list of fit_cell results (dicts {K: (K, 3)}) per
    n.v node, fitted from grazing up to n.v = 1, each cell from its neighbour along n.v and
    from the same cell of the `previous` row (fresh starts only at grazing)."""
    chain = chain or _chain(levels)
    novs, _ = grid_axes(grid)
    if roughness == 0.0:                                     # a mirror: every tap at r, level 0
        return [{K: np.array([[1.0, 0.0, 1.0 / K]] * K) for K in (1, *counts)}] * grid
    row = []
    for i in range(grid):
        starts = ([row[-1]] if row else []) + ([previous[i]] if previous and previous[i][1][0, 1] > 0 else [])
        cell, _ = fit_cell(novs[i], roughness, starts, levels, chain, counts, fresh=(i == 0))
        row.append(cell)
    return row


def fit_tables(levels=LEVELS, grid=GRID, counts=TAP_COUNTS, progress=None, rows=None):
    """{K: table (rows, grid n.v, K, 3)} for the roughness rows 0 .. rows - 1 (default all),
    each row continued from the one before."""
    chain = _chain(levels)
    _, roughness = grid_axes(grid)
    fitted, previous = [], None
    for r in roughness[:rows]:
        previous = fit_row(float(r), previous, levels, grid, chain, counts)
        fitted.append(previous)
        if progress:
            progress(1)
    return {K: canonical(np.stack([[cell[K] for cell in row] for row in fitted])) for K in counts}


def canonical(table):
    """The table with every node's taps in one order, so that the bilinear interpolation
    between nodes blends like with like: a tap of zero weight moved onto the node's
    strongest tap (it changes nothing there), then the taps sorted by s, then lod."""
    table = table.copy()
    for taps in table.reshape(-1, table.shape[2], 3):
        live = taps[:, 2] > 1e-4
        if live.any() and not live.all():
            strongest = taps[np.argmax(taps[:, 2])].copy()
            taps[~live, 0], taps[~live, 1], taps[~live, 2] = strongest[0], strongest[1], 0.0
        taps[:] = taps[np.lexsort((taps[:, 1], taps[:, 0]))]
    return table


# --------------------------------------------------------------------------- the stored tables

def dominant_mix_rows(grid=GRID):
    """Frostbite's mix factor at each roughness row of the table."""
    _, roughness = grid_axes(grid)
    return np.array([dominant_mix(r * r) for r in roughness])


def relative(table):
    """The table (rows 0 .. of a grid of table.shape[1] columns) with each tap's s stored as
    ds = s - dominant_mix(alpha) of its row: what the shader adds Frostbite's mix factor at the
    pixel's own roughness to."""
    out = table.copy()
    out[..., 0] -= dominant_mix_rows(table.shape[1])[:table.shape[0], None, None]
    return out


def dominant_nodes(table, levels=LEVELS):
    """A relative table whose every node is the dominant direction: each tap at ds = 0 and
    lod = roughness (L - 1), the weights those of `table` (so that a node blends with fitted
    neighbours weight for weight)."""
    out = table.copy()
    _, roughness = grid_axes(table.shape[1])
    out[..., 0] = 0.0
    out[..., 1] = (roughness[:table.shape[0]] * (levels - 1))[:, None, None]
    return out


def assemble(table, keep, levels=LEVELS):
    """The relative table with the nodes where `keep` (grid, grid) is False set to the
    dominant direction (dominant_nodes)."""
    return np.where(keep[:, :, None, None], table, dominant_nodes(table, levels))


def table_record(table, fitted, keep, validation, levels=LEVELS):
    """The JSON record of a table (what tools/fit_multitap.py writes): the shipped `table`, the
    kernel-norm fit it came from (`fitted`), which nodes keep their fit (the others hold the
    dominant direction) and the validation that chose them."""
    grid = table.shape[0]
    return {
        "taps": int(table.shape[2]),
        "levels": int(levels),
        "grid": int(grid),
        "axes": f"row j: roughness j/{grid - 1}; column i: n.v = max(i/{grid - 1}, {NOV_MIN})",
        "tap": "(ds, lod, w): direction normalize(mix(n, r, s)), s = ds + (1 - a)(sqrt(1 - a) + a) "
               "(Frostbite's dominant mix at the pixel's a = roughness^2), lod in levels of an "
               f"{levels}-level chain (level i holds roughness i/{levels - 1}), weight w; "
               "sum of w = 1",
        "table": np.round(table, 6).tolist(),
        "fitted": np.round(fitted, 6).tolist(),
        "keep": keep.astype(int).tolist(),
        "validation": validation,
    }


def table_for(levels, taps=4, lobe="ggx", what="the multi-tap lookup"):
    """The stored K-tap table for a chain of `levels` `lobe` levels; UsageError (naming
    `what`) for a chain or K it was not fitted for."""
    if taps not in TAP_COUNTS:
        raise UsageError(f"{what}: envbake's tables have {', '.join(map(str, TAP_COUNTS))} taps, "
                         f"not {taps}")
    if levels != LEVELS or lobe != "ggx":
        raise UsageError(f"{what}: envbake's multi-tap tables are fitted for {LEVELS}-level GGX "
                         f"chains, not {levels} {lobe} levels; bake with --levels {LEVELS} (the "
                         "default)")
    return load_table(taps)[0]


def load_table(K):
    """The stored table for K taps: (grid, grid, K, 3) rows (ds, lod, w), and its record."""
    if K not in TAP_COUNTS:
        raise ValueError(f"multi-tap tables exist for K = {', '.join(map(str, TAP_COUNTS))}")
    text = resources.files(__package__).joinpath("tables").joinpath(TABLE_FILE.format(K=K)).read_text("utf-8")
    record = json.loads(text)
    return np.asarray(record["table"], np.float64), record


TEXTURE_LAYOUT = ("a G x KG texture, RGBA = (ds, lod, w, 0): tap k in rows kG .. kG + G - 1 (row 0 "
                  "first), column i: n.v = i/(G-1), row kG + j: roughness j/(G-1); tap direction "
                  "normalize(mix(n, r, ds + (1 - a)(sqrt(1 - a) + a))), a = roughness^2, lod in "
                  "levels of the chain, weight w (sum 1); sample "
                  "with linear filtering at ((i + .5)/G, (kG + j + .5)/(KG))")


def taps_texture(table):
    """The table (G, G, K, 3) as the shader's texture (K G, G, 4) float32."""
    grid, _, K, _ = table.shape
    tex = np.zeros((K * grid, grid, 4), np.float32)
    for k in range(K):
        tex[k * grid:(k + 1) * grid, :, :3] = table[:, :, k, :]
    return tex
