"""The runtime probe filter (`--method fast`, `envbake fastfilter`): Manson & Sloan's fast
filtering of reflection probes ("Fast Filtering of Reflection Probes", EGSR 2016) with
envbake's own fitted taps, as GPU passes an engine runs every frame and, here, their CPU twin.

Level 0 (a cube of face N) is the environment. Pass 1 builds its quadratic B-spline pyramid
P_1 .. P_7 (sphere/bspline.py). Pass 2 writes each texel r of level i (face N >> i, GGX at
alpha_i = (i/(L-1))^2, SPEC.md) as a weighted sum of T_i pyramid texels, the taps, fitted by
tools/fit_fastfilter.py to the level's kernel through the pyramid's exact response:

    +-------------------------------------------------------------------------------+
    |  P_i(r) = sum_t w_t(r) P_(k_t)[a_t(r)]  +  sum_c phi_c E_c K~_i(r, d_c, s_c)   |
    |                                                                               |
    |  K_i(r, l) = D_alpha_i(h) (r.l)+ / integral D_alpha_i(h) (r.l)+ dl            |
    +-------------------------------------------------------------------------------+

The taps (pyramid level k_t, texel a_t, weight w_t) depend on the texel's position: one set per
texel of 1/8 of a face, the other 47/48 of the sphere reached through the cube's symmetries
(fold / unfold below), so each texel has its own weights and the face's distortion costs
nothing. Each tap is one texel read; its 16-bit address (a texel of P_2 .. P_7) and half-float
weight share one 32-bit word, four to a table texel, so T taps cost T + T/4 reads.

The second sum is the hot pass of the levels from HOT_FROM_LEVEL on (wide lobes, whose kernel
reaches the horizon, where a B-spline sum cannot follow the kink of (r.l)+ under a sun): the
excess H = L (1 - T/Y)+ of texels brighter than T = HOT_RATIO x the mean luminance is gathered
per cell of HOT_GRID x HOT_GRID per face into its energy E_c, luminance-weighted mean direction
d_c and spread s_c^2 = 2 (1 - |mean direction|); a compact cell (s_c below HOT_SPREAD) becomes
a point, its kernel taken at d_c with the second-order correction for its spread,

    K~(r, d, s) = K(r.d) + s^2/4 Lap K(r.d),   Lap f(mu) = (1 - mu^2) f'' - 2 mu f'

and leaves the residual L - phi_c H, whose own pyramid those levels' taps read. phi_c ramps
from 1 to 0 across HOT_SPREAD, so the split is continuous in the data and the GPU and the CPU
agree to rounding. Level 1 reads the pyramid of L itself.
"""
import functools
import io
import json
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np
from numba import njit, prange

from ..config import NJIT, NJIT_PARALLEL
from ..errors import UsageError
from ..sphere import bspline
from ..sphere.geometry import cube_solid_angles

TABLE_FILE = "fastfilter_{size}x{levels}.npz"   # in lighting/tables/, by tools/fit_fastfilter.py
TABLE_SIZE, TABLE_LEVELS = 256, 6           # the chain the shipped tables are fitted for
FIRST_ATOM_LEVEL, LAST_ATOM_LEVEL = 2, 7    # taps read these pyramid levels
READ_BUDGET = 128                           # texture reads per texel, every level
HOT_RATIO = 16.0                            # hot texels: luminance above this x the mean (64: studio 2.4%)
HOT_GRID = 2                                # hot cells per face side
HOT_SPREAD = (0.05, 0.1)                    # radians: a cell is a point below, residual above
HOT_FROM_LEVEL = 2                          # levels that read the residual and the hot points
HOT_READS = 6 * HOT_GRID * HOT_GRID         # one packed texel per hot cell


# --------------------------------------------------------------------------- the cube's symmetry

@njit(**NJIT)
def texel_vector(face, i, j, n):
    """The integer vector n x (the face table's unnormalised direction) of texel (column i,
    row j) of an n-face: one component +-n, the others odd (SPEC.md's table at 2(i + .5)/n - 1)."""
    s = 2 * i + 1 - n
    t = 2 * j + 1 - n
    if face == 0:
        return n, -t, -s
    if face == 1:
        return -n, -t, s
    if face == 2:
        return s, n, t
    if face == 3:
        return s, -n, -t
    if face == 4:
        return s, -t, n
    return -s, -t, -n


@njit(**NJIT)
def vector_texel(x, y, z, n):
    """(face, column, row) of an integer texel vector (the inverse of texel_vector)."""
    if x == n:
        return 0, (n - 1 - z) >> 1, (n - 1 - y) >> 1
    if x == -n:
        return 1, (n - 1 + z) >> 1, (n - 1 - y) >> 1
    if y == n:
        return 2, (n - 1 + x) >> 1, (n - 1 + z) >> 1
    if y == -n:
        return 3, (n - 1 + x) >> 1, (n - 1 - z) >> 1
    if z == n:
        return 4, (n - 1 + x) >> 1, (n - 1 - y) >> 1
    return 5, (n - 1 - x) >> 1, (n - 1 - y) >> 1


@njit(**NJIT)
def fold(face, i, j, n):
    """The symmetry that carries texel (face, i, j) of an n-face into the fundamental 1/48 of
    the sphere, x >= y >= z >= 0 (face +X, column i' < n/2, row j' <= i'): (position index
    i'(i' + 1)/2 + j', the axes a0 a1 a2 and signs s0 s1 s2 with canonical component m = |v[a_m]|,
    v[a_m] = s_m canonical[m]). Ties between the two minor components keep axis order."""
    v = texel_vector(face, i, j, n)
    a0 = 0 if abs(v[0]) == n else (1 if abs(v[1]) == n else 2)
    a1 = 1 if a0 == 0 else 0
    a2 = 1 if a0 == 2 else 2
    if abs(v[a2]) > abs(v[a1]):
        a1, a2 = a2, a1
    c1 = abs(v[a1])
    c2 = abs(v[a2])
    s0 = 1 if v[a0] > 0 else -1
    s1 = 1 if v[a1] > 0 else -1
    s2 = 1 if v[a2] > 0 else -1
    col = (n - 1 - c2) // 2
    row = (n - 1 - c1) // 2
    return col * (col + 1) // 2 + row, a0, a1, a2, s0, s1, s2


def canonical_positions(n):
    """(column, row) of the fundamental texels of an n-face in position order."""
    return [(i, j) for i in range(n // 2) for j in range(i + 1)]


# --------------------------------------------------------------------------- tables

def atom_starts(size=TABLE_SIZE):
    """{pyramid level k: first flat address} of the taps' address space, levels FIRST_ATOM_LEVEL
    .. LAST_ATOM_LEVEL in order, texel (face, row, column) of level k at
    start_k + (face n_k + row) n_k + column."""
    starts, at = {}, 0
    for k in range(FIRST_ATOM_LEVEL, LAST_ATOM_LEVEL + 1):
        starts[k] = at
        at += 6 * (size >> k) ** 2
    if at > 1 << 16:
        raise ValueError(f"a {size} chain's taps need {at} addresses, more than 16 bits hold")
    return starts


def encode_taps(addresses, weights):
    """(P, T) uint32 words: address << 16 | half-float bits of the weight. The halves of each
    position are nudged (its largest weight) so that they sum to 1 as float32, exactly enough
    for a white furnace."""
    w = np.asarray(weights, np.float64)
    half = w.astype(np.float16)
    for p in range(w.shape[0]):
        big = int(np.argmax(np.abs(w[p])))
        rest = float(half[p].astype(np.float32).sum(dtype=np.float64)) - float(half[p, big])
        half[p, big] = np.float16(1.0 - rest)
    bits = half.view(np.uint16).astype(np.uint32)
    return (np.asarray(addresses, np.uint32) << np.uint32(16)) | bits


def decode_taps(words):
    """(addresses (P, T) int64, weights (P, T) float32) of encode_taps' words."""
    words = np.asarray(words, np.uint32)
    weights = (words & np.uint32(0xFFFF)).astype(np.uint16).view(np.float16).astype(np.float32)
    return (words >> np.uint32(16)).astype(np.int64), weights


@dataclass
class Tables:
    """The fitted taps of a (size, levels) chain: taps[i] (P_i, T_i) uint32 words for level
    i >= 1 (position order of canonical_positions), and what the fit used (`fit`)."""
    size: int
    levels: int
    taps: dict
    fit: dict

    def reads(self, level):
        """Texture reads per texel of `level`: taps, table texels, hot cells."""
        t = self.taps[level].shape[1]
        return t + -(-t // 4) + (HOT_READS if level >= HOT_FROM_LEVEL else 0)

    def to_bytes(self):
        buf = io.BytesIO()
        np.savez_compressed(buf, size=self.size, levels=self.levels,
                            fit=np.frombuffer(json.dumps(self.fit, sort_keys=True).encode(), np.uint8),
                            **{f"taps_{i}": t for i, t in self.taps.items()})
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data):
        with np.load(io.BytesIO(data)) as z:
            taps = {int(k.split("_")[1]): np.asarray(z[k], np.uint32) for k in z.files
                    if k.startswith("taps_")}
            return cls(int(z["size"]), int(z["levels"]), taps, json.loads(bytes(z["fit"]).decode()))


@functools.lru_cache(maxsize=2)
def load_tables(size=TABLE_SIZE, levels=TABLE_LEVELS):
    """The shipped tables of a (size, levels) chain (UsageError when there are none)."""
    check_chain(size, levels)
    path = resources.files(__package__).joinpath("tables", TABLE_FILE.format(size=size, levels=levels))
    return Tables.from_bytes(path.read_bytes())


def tap_vectors(tables, level):
    """Per tap of `level`: (pyramid level k, canonical integer vector u (3,)) as (P, T) int32
    and (P, T, 3) int32 arrays, and the weights (P, T) float32, for the CPU twin."""
    addresses, weights = decode_taps(tables.taps[level])
    starts = atom_starts(tables.size)
    k = np.full(addresses.shape, -1, np.int32)
    for lv in sorted(starts):
        k[addresses >= starts[lv]] = lv
    u = np.zeros(addresses.shape + (3,), np.int32)
    for lv, start in starts.items():
        m = k == lv
        n = tables.size >> lv
        local = addresses[m] - start
        face, rest = np.divmod(local, n * n)
        row, col = np.divmod(rest, n)
        s = 2 * col + 1 - n
        t = 2 * row + 1 - n
        table = {0: (n + 0 * s, -t, -s), 1: (-n + 0 * s, -t, s), 2: (s, n + 0 * s, t),
                 3: (s, -n + 0 * s, -t), 4: (s, -t, n + 0 * s), 5: (-s, -t, -n + 0 * s)}
        vec = np.zeros((m.sum(), 3), np.int64)
        for f, (x, y, z) in table.items():
            sel = face == f
            vec[sel] = np.stack([x[sel], y[sel], z[sel]], 1)
        u[m] = vec
    return k, u, weights


# --------------------------------------------------------------------------- the CPU twin

@njit(**NJIT)
def unfold(u0, u1, u2, a0, a1, a2, s0, s1, s2):
    """The texel vector whose fold is (a, s) and whose canonical vector is u: v[a_m] = s_m u_m."""
    x = s0 * u0 if a0 == 0 else (s1 * u1 if a1 == 0 else s2 * u2)
    y = s0 * u0 if a0 == 1 else (s1 * u1 if a1 == 1 else s2 * u2)
    z = s0 * u0 if a0 == 2 else (s1 * u1 if a1 == 2 else s2 * u2)
    return x, y, z


@njit(**NJIT)
def hot_kernel(mu, alpha, spread2, norm):
    """K~(r, d, s) of the module docstring at mu = r.d: GGX's D(h)(r.l)+ / norm with the
    spread's second-order term, never negative; D(h) in mu through NoH^2 = (1 + mu)/2."""
    if mu <= 0.0:
        return 0.0
    a2 = alpha * alpha
    gp = 0.5 * (a2 - 1.0)
    g = 1.0 + gp * (1.0 + mu)
    d = a2 / (math.pi * g * g)
    d1 = -2.0 * gp * d / g                      # dD/dmu
    d2 = 6.0 * gp * gp * d / (g * g)            # d2D/dmu2
    k1 = d + mu * d1
    k2 = 2.0 * d1 + mu * d2
    value = mu * d + 0.25 * spread2 * ((1.0 - mu * mu) * k2 - 2.0 * mu * k1)
    return max(value, 0.0) / norm


@njit(**NJIT)
def orbits(n):
    """The texels of an n-face cube grouped by their fundamental position: (first (P + 1,),
    texels (6 n^2,) flat indices (face n + row) n + column, folds (6 n^2, 6) the axes and signs
    of each)."""
    total = 6 * n * n
    count = (n // 2) * (n // 2 + 1) // 2
    first = np.zeros(count + 1, np.int64)
    position = np.empty(total, np.int64)
    fold_of = np.empty((total, 6), np.int64)
    for t in range(total):
        face = t // (n * n)
        j = (t // n) % n
        i = t % n
        p, a0, a1, a2, s0, s1, s2 = fold(face, i, j, n)
        position[t] = p
        fold_of[t, 0] = a0
        fold_of[t, 1] = a1
        fold_of[t, 2] = a2
        fold_of[t, 3] = s0
        fold_of[t, 4] = s1
        fold_of[t, 5] = s2
        first[p + 1] += 1
    for p in range(count):
        first[p + 1] += first[p]
    fill = first[:-1].copy()
    texels = np.empty(total, np.int64)
    folds = np.empty((total, 6), np.int64)
    for t in range(total):
        q = fill[position[t]]
        fill[position[t]] += 1
        texels[q] = t
        folds[q] = fold_of[t]
    return first, texels, folds


@njit(**NJIT)
def symmetry(a0, a1, a2, s0, s1, s2):
    """The index 0 .. 47 of a fold's symmetry (axes a, signs s): 8 x the axis permutation's
    index (2 a0 + [a1 > a2]) + the signs' bits."""
    return 8 * (2 * a0 + (1 if a1 > a2 else 0)) + 4 * (s0 > 0) + 2 * (s1 > 0) + (s2 > 0)


@njit(**NJIT_PARALLEL)
def address_maps(size):
    """(48, A) int64: for each symmetry, the tap address (atom_starts' flat space of pyramid
    levels FIRST_ATOM_LEVEL ..) that each canonical tap address unfolds to, so a texel's tap
    costs one lookup instead of an unfold and a face search."""
    total = 0
    for k in range(FIRST_ATOM_LEVEL, LAST_ATOM_LEVEL + 1):
        total += 6 * (size >> k) ** 2
    out = np.empty((48, total), np.int64)
    for g in prange(48):
        a0 = g // 16
        rest = (a0 + 1) % 3, (a0 + 2) % 3
        high = (g // 8) % 2 == 1
        a1 = max(rest[0], rest[1]) if high else min(rest[0], rest[1])
        a2 = 3 - a0 - a1
        s0 = 1 if g & 4 else -1
        s1 = 1 if g & 2 else -1
        s2 = 1 if g & 1 else -1
        start = 0
        for k in range(FIRST_ATOM_LEVEL, LAST_ATOM_LEVEL + 1):
            n = size >> k
            for local in range(6 * n * n):
                face = local // (n * n)
                row = (local // n) % n
                col = local % n
                u0, u1, u2 = texel_vector(face, col, row, n)
                x, y, z = unfold(u0, u1, u2, a0, a1, a2, s0, s1, s2)
                f, c, r = vector_texel(x, y, z, n)
                out[g, start + local] = start + (f * n + r) * n + c
            start += 6 * n * n
    return out


@njit(**NJIT_PARALLEL)
def _filter_level(atlas, maps, tap_a, tap_w, n, first, texels, folds, hot_e, hot_d, hot_s2, alpha,
                  norm):
    """One level of face n: every texel from its taps into `atlas` (the flat pyramid levels
    FIRST_ATOM_LEVEL.., texel address x 3 channels) through the address map of its fold's
    symmetry, plus the hot points (hot_e (M, 3) energies, hot_d (M, 3) directions, hot_s2
    (M,) spreads). The texels of one fundamental position (orbits) are done together, so each
    table row is read once."""
    out = np.empty((6 * n * n, 3), np.float32)
    taps = tap_w.shape[1]
    for p in prange(first.shape[0] - 1):
        for q in range(first[p], first[p + 1]):
            t = texels[q]
            g = symmetry(folds[q, 0], folds[q, 1], folds[q, 2], folds[q, 3], folds[q, 4], folds[q, 5])
            r0 = 0.0
            r1 = 0.0
            r2 = 0.0
            for c in range(taps):
                w = tap_w[p, c]
                if w == 0.0:
                    continue
                at = 3 * maps[g, tap_a[p, c]]
                r0 += w * atlas[at]
                r1 += w * atlas[at + 1]
                r2 += w * atlas[at + 2]
            if hot_e.shape[0]:
                vx, vy, vz = texel_vector(t // (n * n), t % n, (t // n) % n, n)
                inv = 1.0 / math.sqrt(vx * vx + vy * vy + vz * vz)
                for c in range(hot_e.shape[0]):
                    mu = (vx * hot_d[c, 0] + vy * hot_d[c, 1] + vz * hot_d[c, 2]) * inv
                    kc = hot_kernel(mu, alpha, hot_s2[c], norm)
                    r0 += kc * hot_e[c, 0]
                    r1 += kc * hot_e[c, 1]
                    r2 += kc * hot_e[c, 2]
            out[t, 0] = r0
            out[t, 1] = r1
            out[t, 2] = r2
    return out.reshape(6, n, n, 3)


def atlas_of(levels):
    """The pyramid levels FIRST_ATOM_LEVEL .. LAST_ATOM_LEVEL of `levels` (a bspline.pyramid)
    as one flat float32 array: tap address a's texel at 3 a."""
    return np.concatenate([np.ascontiguousarray(levels[k], np.float32).reshape(-1)
                           for k in range(FIRST_ATOM_LEVEL, LAST_ATOM_LEVEL + 1)])


@njit(**NJIT)
def _face_solid_angles(n):
    h = 2.0 / n
    out = np.empty((n, n))
    for j in range(n):
        for i in range(n):
            out[j, i] = bspline.texel_solid_angle(-1.0 + h * i, -1.0 + h * j, h)
    return out


@functools.lru_cache(maxsize=4)
def texel_solid_angles(n):
    """(6 n n,) solid angles by bspline.texel_solid_angle, what the GPU's hot passes use."""
    return np.tile(_face_solid_angles(n).reshape(-1), 6)


@njit(**NJIT_PARALLEL)
def _hot_sums(level0, omega, weights, ratio, grid):
    """Per hot cell (grid x grid a face, cells (face grid + row) grid + column): sum omega H
    (3), sum omega Y_H, sum omega Y_H d (3), with H = L (1 - T/Y)+ and T = ratio x the mean
    luminance (the cells' sums of omega Y, added in cell order): each cell by one thread in
    texel order, whatever the thread count."""
    n = level0.shape[1]
    m = n // grid
    cells = 6 * grid * grid
    lum = np.zeros(cells)
    for c in prange(cells):
        face = c // (grid * grid)
        cj = (c // grid) % grid
        ci = c % grid
        acc = 0.0
        for j in range(cj * m, cj * m + m):
            for i in range(ci * m, ci * m + m):
                y = (weights[0] * level0[face, j, i, 0] + weights[1] * level0[face, j, i, 1]
                     + weights[2] * level0[face, j, i, 2])
                acc += omega[face, j, i] * y
        lum[c] = acc
    total = 0.0
    for c in range(cells):
        total += lum[c]
    threshold = ratio * total / (4.0 * math.pi)
    sums = np.zeros((cells, 7))
    for c in prange(cells):
        face = c // (grid * grid)
        cj = (c // grid) % grid
        ci = c % grid
        for j in range(cj * m, cj * m + m):
            for i in range(ci * m, ci * m + m):
                y = (weights[0] * level0[face, j, i, 0] + weights[1] * level0[face, j, i, 1]
                     + weights[2] * level0[face, j, i, 2])
                if y <= threshold:
                    continue
                excess = 1.0 - threshold / y
                w = omega[face, j, i]
                hot_y = w * excess * y
                x, yy, z = texel_vector(face, i, j, n)
                inv = 1.0 / math.sqrt(x * x + yy * yy + z * z)
                for k in range(3):
                    sums[c, k] += w * excess * level0[face, j, i, k]
                sums[c, 3] += hot_y
                sums[c, 4] += hot_y * x * inv
                sums[c, 5] += hot_y * yy * inv
                sums[c, 6] += hot_y * z * inv
    return threshold, sums


@njit(**NJIT_PARALLEL)
def _residual(level0, weights, threshold, phi, grid):
    """L - phi_c H of every texel (H = L (1 - T/Y)+, c its hot cell)."""
    n = level0.shape[1]
    m = n // grid
    out = np.empty_like(level0)
    for fj in prange(6 * n):
        face = fj // n
        j = fj % n
        for i in range(n):
            y = (weights[0] * level0[face, j, i, 0] + weights[1] * level0[face, j, i, 1]
                 + weights[2] * level0[face, j, i, 2])
            keep = 1.0
            if y > threshold:
                keep = 1.0 - phi[(face * grid + j // m) * grid + i // m] * (1.0 - threshold / y)
            for k in range(3):
                out[face, j, i, k] = level0[face, j, i, k] * keep
    return out


def hot_split(level0, weights, ratio=HOT_RATIO, grid=HOT_GRID, spread=HOT_SPREAD):
    """(residual (6, n, n, 3) float32, energies (M, 3), directions (M, 3), spreads^2 (M,)) of
    the hot pass (module docstring), M = 6 grid^2 cells, phi folded into the energies; each
    cell as the GPU's packed record holds it (pack_cells)."""
    n = level0.shape[1]
    level0 = np.ascontiguousarray(level0, np.float32)
    weights = np.asarray(weights, np.float64)
    threshold, sums = _hot_sums(level0, texel_solid_angles(n).reshape(6, n, n), weights, ratio, grid)
    energy, y, mean = sums[:, :3], sums[:, 3], sums[:, 4:]
    length = np.linalg.norm(mean, axis=1)
    lit = (length > 0) & (y > 0)
    spread2 = np.where(lit, np.maximum(2.0 * (1.0 - length / np.where(lit, y, 1.0)), 0.0), 0.0)
    low, high = spread
    phi = np.where(lit, np.clip((high - np.sqrt(spread2)) / (high - low), 0.0, 1.0), 0.0)
    residual = _residual(level0, weights, threshold, phi, grid)
    direction = np.where(lit[:, None], mean / np.where(lit, length, 1.0)[:, None], 0.0)
    return (residual,) + unpack_cells(pack_cells(energy * phi[:, None], direction, spread2))


def pack_cells(energy, direction, spread2):
    """The GPU's hot cell records (M, 4) uint32 (fastfilter_shaders.ebPackCell): float bits of
    s = the largest energy, halves of E / s and of spread^2, the direction's octahedral
    coordinates as two 16-bit unorms; zero for a cell without energy."""
    e = np.asarray(energy, np.float32)
    s = e.max(axis=1)
    out = np.zeros((len(e), 4), np.uint32)
    live = s > 0
    ratio = (e[live] / s[live, None]).astype(np.float16).view(np.uint16).astype(np.uint32)
    s2 = np.asarray(spread2, np.float32)[live].astype(np.float16).view(np.uint16).astype(np.uint32)
    d = np.asarray(direction, np.float32)[live]
    o = d[:, :2] / np.abs(d).sum(axis=1, keepdims=True)
    sign = np.where(o >= 0, 1.0, -1.0).astype(np.float32)
    folded = (1.0 - np.abs(o[:, ::-1])) * sign
    o = np.where(d[:, 2:3] < 0, folded, o)
    q = (np.clip(o * 0.5 + 0.5, 0.0, 1.0) * 65535.0 + 0.5).astype(np.uint32)
    out[live, 0] = s[live].view(np.uint32)
    out[live, 1] = ratio[:, 0] | (ratio[:, 1] << 16)
    out[live, 2] = ratio[:, 2] | (s2 << 16)
    out[live, 3] = q[:, 0] | (q[:, 1] << 16)
    return out


def unpack_cells(cells):
    """(energies (M, 3), directions (M, 3), spreads^2 (M,)) of pack_cells' records, as the
    filter pass reads them (float64)."""
    cells = np.asarray(cells, np.uint32)
    s = cells[:, 0].view(np.float32).astype(np.float64)

    def half(bits):
        return (bits & np.uint32(0xFFFF)).astype(np.uint16).view(np.float16).astype(np.float64)
    energy = s[:, None] * np.stack([half(cells[:, 1]), half(cells[:, 1] >> 16), half(cells[:, 2])], 1)
    spread2 = half(cells[:, 2] >> 16)
    o = np.stack([cells[:, 3] & 0xFFFF, cells[:, 3] >> 16], 1).astype(np.float64) / 65535.0 * 2.0 - 1.0
    d = np.concatenate([o, 1.0 - np.abs(o).sum(axis=1, keepdims=True)], 1)
    sign = np.where(o >= 0, 1.0, -1.0)
    d[:, :2] = np.where(d[:, 2:3] < 0, (1.0 - np.abs(o[:, ::-1])) * sign, o)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    live = cells[:, 0] != 0
    return (np.where(live[:, None], energy, 0.0), np.where(live[:, None], d, 0.0),
            np.where(live, spread2, 0.0))


NO_HOT = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))


@functools.lru_cache(maxsize=16)
def _orbits(n):
    return orbits(n)


@functools.lru_cache(maxsize=2)
def _address_maps(size):
    return address_maps(size)


def level_taps(tables, level):
    """(addresses (P, T) int64, weights (P, T) float32) of `level`, C-contiguous."""
    addresses, weights = decode_taps(tables.taps[level])
    return np.ascontiguousarray(addresses), np.ascontiguousarray(weights)


def fast_chain(level0, weights, levels=TABLE_LEVELS, progress=None, tables=None):
    """The chain of a 'gl' cube level0 (6, N, N, 3) by the runtime probe filter: [level0,
    level 1, ..] (6, N >> i, N >> i, 3) float32, what the GPU passes of `envbake fastfilter`
    compute. weights: the colour space's luminance weights (the hot threshold); tables: the
    shipped ones (load_tables) unless given."""
    from .specular import normalisation, roughness_of_levels
    size = level0.shape[1]
    tables = load_tables(size, levels) if tables is None else tables
    level0 = np.ascontiguousarray(level0, np.float32)
    chain = [level0]
    if progress:
        progress(0, 6, 6)
    if levels == 1:
        return chain
    full = atlas_of(bspline.pyramid(level0, LAST_ATOM_LEVEL + 1))
    residual, energy, direction, spread2 = hot_split(level0, weights)
    hot_atlas = atlas_of(bspline.pyramid(residual, LAST_ATOM_LEVEL + 1))
    for level, r in enumerate(roughness_of_levels(levels)[1:], start=1):
        hot = level >= HOT_FROM_LEVEL
        e, d, s2 = (energy, direction, spread2) if hot else NO_HOT
        chain.append(_filter_level(hot_atlas if hot else full, _address_maps(size), *level_taps(tables, level),
                                   size >> level, *_orbits(size >> level), e, d, s2, r * r,
                                   normalisation(r * r)))
        if progress:
            progress(level, 6, 6)
    return chain


def check_chain(size, levels, what="--method fast", other="--method accurate"):
    """UsageError unless the shipped tables cover a (size, levels) chain."""
    if (size, levels) != (TABLE_SIZE, TABLE_LEVELS):
        raise UsageError(f"{what} has taps for a {TABLE_SIZE} face and {TABLE_LEVELS} levels, "
                         f"not --size {size} --levels {levels}: use --size {TABLE_SIZE} "
                         f"--levels {TABLE_LEVELS}, or {other}")


def prefilter_fast(env, size=TABLE_SIZE, levels=None, clamp=None, progress=None, lattice="gl"):
    """`prefilter --method fast`: the chain of `env` (a sphere.environment.Environment) by the
    runtime probe filter, as the GPU passes compute it. Level 0 is the area average of `env`
    (sphere/resample.py's to_cube: exact overlaps, cheaper here than one bilinear lookup a
    texel), as --method accurate's."""
    from .colour import luminance_weights
    from .specular import clamped_source, default_levels
    from ..sphere.resample import to_cube
    levels = default_levels(size) if levels is None else levels
    check_chain(size, levels)
    if lattice != "gl":
        raise UsageError("--method fast makes the GPU's cube lattice (DDS, KTX2), not OpenEXR's: "
                         "write .dds or .ktx2, or use --method accurate")
    weights = luminance_weights(env.colour_space)
    level0 = to_cube(clamped_source(env, clamp, weights), size)
    return fast_chain(level0, weights, levels, progress)


# --------------------------------------------------------------------------- what the GPU needs

def table_texture(tables):
    """(words (height, width, 4) uint32 of the RGBA32UI tap texture, first row of each level
    {level: row}, taps of each level {level: T}): level i's position p in row rows[i] + p,
    its taps four to a texel, zeros after the last."""
    width = max(-(-t.shape[1] // 4) for t in tables.taps.values())
    rows, counts, blocks, at = {}, {}, [], 0
    for level in sorted(tables.taps):
        words = tables.taps[level]
        block = np.zeros((words.shape[0], width * 4), np.uint32)
        block[:, :words.shape[1]] = words
        blocks.append(block.reshape(words.shape[0], width, 4))
        rows[level], counts[level] = at, int(words.shape[1])
        at += words.shape[0]
    return np.concatenate(blocks), rows, counts


def gpu_data(tables, weights):
    """Everything the GPU passes take besides level 0 (JSON-ready but for 'taps', the table
    texture's words): sizes, per-level table rows, tap counts, alpha and C(alpha), the hot
    pass's constants and the luminance weights."""
    from .specular import normalisation, roughness_of_levels
    words, rows, counts = table_texture(tables)
    alphas = [r * r for r in roughness_of_levels(tables.levels)]
    return {"size": tables.size, "levels": tables.levels, "tableWidth": int(words.shape[1]),
            "tableHeight": int(words.shape[0]), "taps": words,
            "rows": [0] + [rows[i] for i in range(1, tables.levels)],
            "tapCounts": [0] + [counts[i] for i in range(1, tables.levels)],
            "alphas": alphas, "norms": [1.0] + [normalisation(a) for a in alphas[1:]],
            "hotRatio": HOT_RATIO, "hotGrid": HOT_GRID, "spread": list(HOT_SPREAD),
            "hotFrom": HOT_FROM_LEVEL, "luminance": [float(w) for w in weights],
            "reads": [0] + [tables.reads(i) for i in range(1, tables.levels)]}
