"""GGX-prefiltered specular cube maps: the first factor of the split sum (Karis 2013).

Level i of L holds perceptual roughness r_i = i/(L-1), alpha = r_i^2, and with n = v = r a
texel of direction r stores (SPEC.md)

    +-------------------------------------------------+
    |            integral L(l) D(h) (r.l)+ dl         |
    |  P(r) = ---------------------------------       |
    |              integral D(h) (r.l)+ dl            |
    +-------------------------------------------------+     h = normalize(r + l)

The weight D(h)(r.l)+ depends only on the angle between r and l, so P is a convolution of
the sphere with a zonal kernel. Everything starts from one area resampling of the source
onto a cube (sphere/resample.py: each texel the source's exact area average). Then, per level:

- Level 0 (alpha = 0) is that cube itself (or the source resampled at the level's size):
  area-exact, with no split, no points and no splats; a cube on the output's lattice is
  its own level 0.
- Wide lobes (r >= 0.4 at the default sizes, Split.mip_points): P summed directly over an
  energy mip of the whole environment whose texels are at most 1/3 of the lobe across, each
  texel's energy at its luminance-weighted centre (energy_mips), so a sun stays where it is:

      +-----------------------------------------------+
      |           sum_j L_j omega_j D(h_j)(r.c_j)+    |
      |  P(r) = ------------------------------------  |
      |            sum_j omega_j D(h_j)(r.c_j)+       |
      +-----------------------------------------------+     c_j the texel's centre of energy

- Narrow lobes (r = 0.2): L = L_res + L_hot on the cube.
  L_hot: the texels brighter than T = 8x the mean luminance (a sun 30,000x the sky, lamps,
  windows; in mostly dark scenes T drops to 8x the median, never below 1/20 of the mean,
  see split_hot). Each is a point of energy E_j = L_hot,j omega_j at its direction, merged
  per level into clusters much smaller than the lobe. Their part, sum_j E_j D(h_j)(r.w_j)+ /
  C(alpha), is exact up to the cluster size: no fireflies, energy kept. It is summed over a
  tree of cube-grid cells (Split.hot_tree, as Barnes & Hut's): clusters within 2 lobe widths
  of r one by one, farther cells as single points once r is 5 cell radii away.
  L_res = L min(1, T/Y): the rest, with luminance at most T. Its part is estimated by
  importance sampling h ~ D(h)(n.h) with Hammersley points and *filtered* importance sampling
  (Krivanek & Colbert 2008): each sample reads the residual pyramid at the whole level
  nearest the one whose texel solid angle matches the sample's, lod = 1/2 log2(omega_s /
  omega_p) - 1/2, with omega_s = 1 / (N pdf(l)), pdf(l) = D / 4 (n = v), omega_p = 4 pi /
  (6 S^2):

      +-----------------------------------------+
      |              sum L_res(l_k) (n.l_k)     |
      |  P_res(r) = ------------------------    |
      |                  sum (n.l_k)            |
      +-----------------------------------------+

  With n = v = r every texel uses the same samples in its own tangent frame, so the sample
  set (directions, weights, lods) is computed once per level.

C(alpha) = integral D(h)(n.l)+ dl = 4 integral_0^{1/(1+a^2)} (2 c(u) - 1) du with the GGX
sampling map c(u) = cos^2 theta_h = (1 - u)/(1 + (a^2 - 1) u), by quadrature.
"""
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .brdf import d_ggx
from .colour import luminance_weights
from .roughness import CMFT_GLOSS_BIAS, CMFT_GLOSS_SCALE, level_roughness
from ..config import MAX_SIZE, NJIT, NJIT_FAST, SPECULAR_MIN_FACE, SPECULAR_SIZE
from ..errors import UsageError
from ..threads import for_rows
from ..sphere.geometry import (cube_directions, cube_solid_angles, directions_to_face,
                               lattice_code, texel_direction, texel_directions)
from ..sphere.resample import Source, cube_pyramid, pad_pyramid, sample_cube_trilinear, to_cube
from ..sphere.sampling import hammersley, sample_ggx_half_vector

HOT_RATIO = 8.0         # texels brighter than this times the mean luminance are points
MIN_HOT_RATIO = 0.05    # ... or, in mostly dark scenes, than MEDIAN_RATIO x the median (split_hot),
MEDIAN_RATIO = 8.0     # but never below MIN_HOT_RATIO x the mean
MAX_HOT = 1 << 16       # at most this many hot texels (the threshold rises past it)
LOBES = ("ggx", "phong")
DEFAULT_SAMPLES = 128   # per texel of a sampled level (error ~1/sqrt(samples))
LOD_BIAS = -0.5         # Krivanek & Colbert use +1; measured against the brute force, -0.5 is
                        # 2-4x more accurate at the same cost (benchmarks/)
MAX_SOURCE_SIZE = 512
NEAR_LOBES = 2.0        # hot clusters within this many lobe widths of r count one by one
OPENING = 5.0           # ... beyond that, a tree node is one point once r is OPENING radii away
DIRECT_BUDGET = 320e6   # texel pairs up to which a level sums a mip instead of sampling
FINER_BUDGET = 20e6     # ... and up to which it sums a finer mip than it needs
MOMENT_SIZE = 128       # finest face of the energy mips that direct levels sum
SPLIT_SIZE = 128        # the residual/hot split's face at least (256 on 1024-wide inputs: 4x the points, capped, worse)
DIRECT_TEXELS_PER_LOBE = 6.0   # a direct level sums a mip with texels ~1/3 of its lobe width


# --------------------------------------------------------------------------- level setup

def default_levels(size):
    """Levels from `size` down to an 8 x 8 face (SPEC.md): 256 -> 6."""
    return max(1, int(math.log2(size / SPECULAR_MIN_FACE)) + 1) if size >= SPECULAR_MIN_FACE else 1


def roughness_of_levels(levels):
    return [level_roughness("envbake", i, levels) for i in range(levels)]


def normalisation(alpha, steps=200000, exponent=0):
    """C(alpha) = integral of D(h) (n.l)+ dl over the sphere (see the module docstring);
    for Phong's lobe (exponent n > 0), integral of (r.l)+^n dl = 2 pi / (n + 1)."""
    if exponent > 0:
        return 2.0 * math.pi / (exponent + 1.0)
    a2 = alpha * alpha
    u_max = 1.0 / (1.0 + a2)
    u = (np.arange(steps) + 0.5) / steps * u_max
    c = (1.0 - u) / (1.0 + (a2 - 1.0) * u)
    return float(4.0 * np.mean(2.0 * c - 1.0) * u_max)


def sample_set(alpha, samples, source_size, top_lod, exponent=0):
    """Tangent-frame light directions (M, 3), their weights (M,) and source lods (M,) of the
    Hammersley samples: of GGX with n.l > 0 (weight n.l), or with exponent n > 0 of Phong's
    lobe itself, cos(theta) = u^(1/(n+1)), pdf (n+1)/(2 pi) cos^n (weight 1)."""
    omega_p = 4.0 * math.pi / (6.0 * source_size * source_size)
    dirs, nol, lod = [], [], []
    for k in range(samples):
        u1, u2 = hammersley(k, samples)
        if exponent > 0:
            c = u1 ** (1.0 / (exponent + 1.0))
            sin_t = math.sqrt(max(0.0, 1.0 - c * c))
            pdf = (exponent + 1.0) / (2.0 * math.pi) * c ** exponent
            dirs.append((sin_t * math.cos(2.0 * math.pi * u2), sin_t * math.sin(2.0 * math.pi * u2), c))
            nol.append(1.0)
        else:
            hx, hy, hz = sample_ggx_half_vector(u1, u2, alpha)
            lz = 2.0 * hz * hz - 1.0                      # l = 2 (n.h) h - n
            if lz <= 0.0:
                continue
            pdf = d_ggx(hz, alpha) / 4.0                  # pdf(l) = D (n.h) / (4 v.h), n = v
            dirs.append((2.0 * hz * hx, 2.0 * hz * hy, lz))
            nol.append(lz)
        omega_s = 1.0 / (samples * pdf)
        lod.append(min(max(0.5 * math.log2(omega_s / omega_p) + LOD_BIAS, 0.0), top_lod))
    lod = np.round(np.array(lod, np.float64))      # whole levels: one bilinear lookup each
    return (np.array(dirs, np.float64).reshape(-1, 3), np.array(nol, np.float64), lod)


# --------------------------------------------------------------------------- hot texels

def split_hot(faces, weights, ratio=HOT_RATIO, max_hot=MAX_HOT):
    """(residual faces, hot world directions (M, 3), hot energies (M, 3)) of a 'gl' cube
    (6, n, n, 3): L = L_res + L_hot with L_res = L min(1, T/Y),

        T = max(MIN_HOT_RATIO mean, min(ratio mean, MEDIAN_RATIO median))

    of the luminance (raised to keep at most max_hot texels). The median term bounds the
    residual's contrast in scenes that are mostly dark around bright lights (a studio: mean
    150 x the median), where filtered sampling of the residual would leak the lights into the
    dark; elsewhere T is ratio x the mean. Each hot texel is one point at its centre
    carrying its excess energy (L - L_res) omega."""
    n = faces.shape[1]
    lum = np.tensordot(faces, weights.astype(np.float32), axes=([-1], [0]))
    omega = cube_solid_angles(n)
    mean = float((lum * omega).sum(dtype=np.float64) / (4 * math.pi))
    flat = lum.reshape(-1)
    threshold = max(MIN_HOT_RATIO * mean, min(ratio * mean, MEDIAN_RATIO * float(np.median(flat))))
    none = (faces, np.zeros((0, 3)), np.zeros((0, 3)))
    if threshold <= 0:
        return none
    hot = np.flatnonzero(flat > threshold)
    if hot.size > max_hot:
        threshold = float(np.partition(flat[hot], hot.size - max_hot)[hot.size - max_hot])
        hot = np.flatnonzero(flat > threshold)
    if hot.size == 0:
        return none
    scale = (threshold / flat[hot]).astype(np.float32)          # L_res / L of the hot texels
    residual = faces.reshape(-1, 3).copy()
    hot_radiance = residual[hot].astype(np.float64) * (1.0 - scale[:, None])
    residual[hot] *= scale[:, None]
    texel_omega = np.broadcast_to(omega, (6, n, n)).reshape(-1)[hot]
    return (residual.reshape(faces.shape), texel_directions(hot, n, "gl"),
            hot_radiance * texel_omega[:, None])


def energy_mips(faces, weights, sizes):
    """{m: (directions (3, 6 m^2), (L omega, omega) (4, 6 m^2))} of a 'gl' cube reduced by
    whole blocks of texels to each face size m of `sizes`: the energy and solid angle of the
    block, at its luminance-weighted mean direction (its solid-angle-weighted mean where it
    is black). Summing a lobe over these points keeps a bright texel where it is, whatever
    the block size: the error is second order in the block's spread."""
    n = faces.shape[1]
    omega = np.broadcast_to(cube_solid_angles(n), (6, n, n))[..., None].astype(np.float64)
    dirs = cube_directions(n).astype(np.float64)
    energy = faces.astype(np.float64) * omega
    lum = energy @ weights.astype(np.float64)
    moments = np.concatenate([energy, omega, dirs * lum[..., None], dirs * omega], axis=-1)
    out = {}
    while True:
        m = moments.shape[1]
        if m in sizes:
            block = moments.reshape(-1, 10)
            lit = np.linalg.norm(block[:, 4:7], axis=1) > 0
            d = np.where(lit[:, None], block[:, 4:7], block[:, 7:10])
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            out[m] = (np.ascontiguousarray(d.T), np.ascontiguousarray(block[:, :4].T))
        if m == 1 or m % 2 or m <= min(sizes):
            return out
        moments = moments.reshape(6, m // 2, 2, m // 2, 2, 10).sum(axis=(2, 4))


def reduce_cube(faces, size):
    """Exact 2x2 reductions of a power-of-two cube down to face `size`."""
    from ..sphere.resample import downsample_cube
    while faces.shape[1] > size:
        faces = downsample_cube(np.ascontiguousarray(faces, np.float32))
    return faces


def _group(dirs, energy, weights, grid):
    """Points grouped by the cells of a cube grid of grid x grid per face, in cell order:
    (cell directions (the luminance-weighted mean), cell energies (summed), each point's cell)."""
    face, sc, tc = directions_to_face(dirs)
    col = np.clip(((sc + 1) * 0.5 * grid).astype(np.int64), 0, grid - 1)
    row = np.clip(((tc + 1) * 0.5 * grid).astype(np.int64), 0, grid - 1)
    keys, inverse = np.unique((face * grid + row) * grid + col, return_inverse=True)
    e = np.zeros((keys.size, 3))
    np.add.at(e, inverse, energy)
    lum = np.maximum(energy @ weights, 1e-300)
    d = np.zeros((keys.size, 3))
    np.add.at(d, inverse, dirs * lum[:, None])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d, e, inverse


def grid_for(cell_angle):
    """Cells per face side of a cube grid whose cells are about cell_angle across."""
    return int(min(4096, 2 ** math.ceil(math.log2(max(1.0, 2.0 / cell_angle)))))


def cluster_points(dirs, energy, weights, cell_angle):
    """Merge points into the cells of a cube grid whose texels are about cell_angle across:
    energy summed, direction the luminance-weighted mean. Deterministic (sorted by cell)."""
    if dirs.shape[0] == 0:
        return dirs, energy
    d, e, _ = _group(dirs, energy, weights, grid_for(cell_angle))
    return d, e


# --------------------------------------------------------------------------- the kernel

@njit(**NJIT)
def tangent_frame(x, y, z):
    """Orthonormal t, b with t x b = (x, y, z) (Duff et al. 2017, "Building an Orthonormal
    Basis, Revisited")."""
    sign = 1.0 if z >= 0.0 else -1.0
    a = -1.0 / (sign + z)
    b = x * y * a
    return (1.0 + sign * x * x * a, sign * b, -sign * x), (b, sign + y * y * a, -y)


@njit(**NJIT)
def phong_weight(c, exponent):
    """c^n, for a whole n by repeated squaring (a few multiplies where pow costs tens of
    cycles)."""
    n = int(exponent)
    if n != exponent or n > 1 << 20:
        return c ** exponent
    result = 1.0
    while n > 0:
        if n & 1:
            result *= c
        c *= c
        n >>= 1
    return result


@njit(**NJIT)
def phong_floor(exponent):
    """The cosine below which (r.l)^n is dropped: the lobe outside it holds less than 1e-6 of
    the lobe's integral (2 pi c^n <= 1e-6 x 2 pi / (n + 1))."""
    return math.exp(math.log(1e-6 / (exponent + 1.0)) / exponent)


@njit(**NJIT_FAST)
def lobe_sum(rx, ry, rz, dirs, values, alpha, exponent=0.0):
    """sum_j values_j D(h_j) (r.w_j)+ over directions w_j (dirs (3, N)), for the four rows of
    values (4, N), each up to the constant factor alpha^2/pi of D: with NoH^2 = (1 + r.w)/2,
    D(h)(r.w)+ = alpha^2/pi (r.w)+ / (NoH^2 (alpha^2 - 1) + 1)^2; with exponent n > 0, Phong's
    (r.w)+^n instead."""
    a2 = alpha * alpha
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    x, y, z = dirs[0], dirs[1], dirs[2]
    v0, v1, v2, v3 = values[0], values[1], values[2], values[3]
    if exponent > 0.0:
        floor = phong_floor(exponent)
        for p in range(x.shape[0]):
            c = rx * x[p] + ry * y[p] + rz * z[p]
            if c <= floor:
                continue
            w = phong_weight(c, exponent)
            s0 += v0[p] * w
            s1 += v1[p] * w
            s2 += v2[p] * w
            s3 += v3[p] * w
        return s0, s1, s2, s3
    for p in range(x.shape[0]):
        c = max(rx * x[p] + ry * y[p] + rz * z[p], 0.0)
        f = 0.5 * (1.0 + c) * (a2 - 1.0) + 1.0
        w = c / (f * f)
        s0 += v0[p] * w
        s1 += v1[p] * w
        s2 += v2[p] * w
        s3 += v3[p] * w
    return s0, s1, s2, s3


@njit(**NJIT)
def _node_term(rx, ry, rz, n_dirs, n_energy, k, alpha, exponent):
    c = rx * n_dirs[k, 0] + ry * n_dirs[k, 1] + rz * n_dirs[k, 2]
    if c <= 0.0:
        return 0.0, 0.0, 0.0
    w = phong_weight(c, exponent) if exponent > 0.0 else d_ggx(math.sqrt(0.5 * (1.0 + c)), alpha) * c
    return n_energy[k, 0] * w, n_energy[k, 1] * w, n_energy[k, 2] * w


@njit(**NJIT)
def hot_sum(rx, ry, rz, n_dirs, n_energy, n_cos_open, n_first, n_last, top, stack, alpha,
            exponent=0.0):
    """The hot points' part at r, sum_j E_j D(h_j)(r.w_j)+ (energies already divided by
    C(alpha)), over the tree of Split.hot_tree: from each top node down, a node whose
    direction is farther from r than its opening angle (cosine n_cos_open) adds its aggregate,
    a nearer one its children; leaves (n_first < 0) are the clusters themselves. `stack` is
    scratch space (Split.hot_tree says how much)."""
    h0 = 0.0
    h1 = 0.0
    h2 = 0.0
    # Phong's lobe is dropped below the cosine phong_floor: a node farther than that plus its
    # opening angle (which exceeds its radius) holds nothing of it
    floor = phong_floor(exponent) if exponent > 0.0 else -2.0
    sin_floor = math.sqrt(max(0.0, 1.0 - floor * floor))
    for root in range(top, n_dirs.shape[0]):
        stack[0] = root
        depth = 1
        while depth > 0:
            depth -= 1
            k = stack[depth]
            c = rx * n_dirs[k, 0] + ry * n_dirs[k, 1] + rz * n_dirs[k, 2]
            if floor > -1.0:
                co = n_cos_open[k]
                if co > -1.0 and c < floor * co - sin_floor * math.sqrt(max(0.0, 1.0 - co * co)):
                    continue
            if n_first[k] >= 0 and c >= n_cos_open[k]:
                for child in range(n_first[k], n_last[k]):
                    stack[depth] = child
                    depth += 1
            else:
                t0, t1, t2 = _node_term(rx, ry, rz, n_dirs, n_energy, k, alpha, exponent)
                h0 += t0
                h1 += t1
                h2 += t2
    return h0, h1, h2


@njit(**NJIT)
def _sampled_at(rx, ry, rz, s_dirs, s_nol, wsum, s_lod, pyr, offsets, sizes, n_dirs, n_energy,
                n_cos_open, n_first, n_last, top, stack, alpha, exponent):
    """P(r) of a sampled level: the residual's samples in r's tangent frame plus the hot
    points' part (the module docstring's P_res + L_hot)."""
    t, b = tangent_frame(rx, ry, rz)
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    for k in range(s_dirs.shape[0]):
        lx = t[0] * s_dirs[k, 0] + b[0] * s_dirs[k, 1] + rx * s_dirs[k, 2]
        ly = t[1] * s_dirs[k, 0] + b[1] * s_dirs[k, 1] + ry * s_dirs[k, 2]
        lz = t[2] * s_dirs[k, 0] + b[2] * s_dirs[k, 1] + rz * s_dirs[k, 2]
        cr, cg, cb = sample_cube_trilinear(pyr, offsets, sizes, s_lod[k], lx, ly, lz)
        a0 += cr * s_nol[k]
        a1 += cg * s_nol[k]
        a2 += cb * s_nol[k]
    h0, h1, h2 = hot_sum(rx, ry, rz, n_dirs, n_energy, n_cos_open, n_first, n_last, top,
                         stack, alpha, exponent)
    return a0 / wsum + h0, a1 / wsum + h1, a2 / wsum + h2


@njit(**NJIT)
def _prefilter_rows(row0, row1, n, lattice, face, s_dirs, s_nol, s_lod, pyr, offsets, sizes,
                    n_dirs, n_energy, n_cos_open, n_first, n_last, top, stack_size, alpha,
                    exponent, out):
    """Rows row0 .. row1 - 1 of face `face` (n x n) of a sampled level into out (n, n, 3):
    the filtered samples of the residual plus the hot points' part."""
    wsum = 0.0
    for k in range(s_dirs.shape[0]):
        wsum += s_nol[k]
    stack = np.empty(stack_size, np.int64)
    for j in range(row0, row1):
        for i in range(n):
            rx, ry, rz = texel_direction(lattice, face, i, j, n)
            out[j, i, 0], out[j, i, 1], out[j, i, 2] = _sampled_at(
                rx, ry, rz, s_dirs, s_nol, wsum, s_lod, pyr, offsets, sizes, n_dirs, n_energy,
                n_cos_open, n_first, n_last, top, stack, alpha, exponent)


@njit(**NJIT)
def _prefilter_at_rows(row0, row1, dirs, s_dirs, s_nol, s_lod, pyr, offsets, sizes, n_dirs,
                       n_energy, n_cos_open, n_first, n_last, top, stack_size, alpha, exponent,
                       out):
    """_prefilter_rows at given directions dirs[row0:row1] (K, 3) into out (K, 3)."""
    wsum = 0.0
    for k in range(s_dirs.shape[0]):
        wsum += s_nol[k]
    stack = np.empty(stack_size, np.int64)
    for p in range(row0, row1):
        out[p, 0], out[p, 1], out[p, 2] = _sampled_at(
            dirs[p, 0], dirs[p, 1], dirs[p, 2], s_dirs, s_nol, wsum, s_lod, pyr, offsets, sizes,
            n_dirs, n_energy, n_cos_open, n_first, n_last, top, stack, alpha, exponent)


@njit(**NJIT)
def _direct_rows(row0, row1, dirs, src_dirs, src_energy, alpha, exponent, out):
    """P(r) at dirs[row0:row1] (K, 3) into out (K, 3), summed over source points (src_dirs
    (3, N)): sum L_j omega_j w_j / sum omega_j w_j with w_j = D(h_j)(r.w_j)+ (src_energy rows:
    L omega, omega)."""
    for k in range(row0, row1):
        a0, a1, a2, wsum = lobe_sum(dirs[k, 0], dirs[k, 1], dirs[k, 2], src_dirs, src_energy,
                                    alpha, exponent)
        out[k, 0] = a0 / wsum
        out[k, 1] = a1 / wsum
        out[k, 2] = a2 / wsum


def direct_at(dirs, src_dirs, src_energy, alpha, exponent=0.0):
    """_direct_rows at every one of `dirs` (K, 3): (K, 3) float64."""
    dirs = np.ascontiguousarray(dirs, np.float64)
    out = np.empty((dirs.shape[0], 3))
    for_rows(_direct_rows, dirs.shape[0], dirs, src_dirs, src_energy, float(alpha),
             float(exponent), out)
    return out


def lobe_width(alpha, exponent=0):
    """Angle from r at which D(h)(r.l) falls to half its peak: about 1.29 alpha for small
    alpha (tan theta_h = 0.64 alpha, theta_l = 2 theta_h), 60 degrees at alpha = 1; for
    Phong's (r.l)^n, acos(2^(-1/n)) (about sqrt(2 ln 2 / n))."""
    if exponent > 0:
        return min(math.acos(2.0 ** (-1.0 / exponent)), math.pi / 3)
    return min(2.0 * math.atan(0.6436 * alpha), math.pi / 3)


def direct_source_size(alpha, exponent=0):
    """Face size m of the coarsest mip whose texels (2/m radians) are at most 1/3 of the lobe
    width across: with each texel's energy at its luminance-weighted centre (energy_mips),
    levels r >= 0.4 measured within 0.12% of the brute force on the 18 photographed HDRIs."""
    return 2 ** math.ceil(math.log2(DIRECT_TEXELS_PER_LOBE / lobe_width(alpha, exponent)))


# --------------------------------------------------------------------------- orchestration

def level_method(n, alpha, source_size, exponent=0):
    """(direct, m): whether a level of face n sums the m-face mip of the source directly
    (wide lobes, where that is cheap: 6 n^2 x 6 m^2 / 2 pairs within DIRECT_BUDGET) or
    importance-samples the source pyramid (narrow lobes)."""
    m = min(direct_source_size(alpha, exponent), source_size)
    return 6 * n * n * 3 * m * m <= DIRECT_BUDGET, m


def plan(size, levels, samples, source_size):
    """Per level after 0: (roughness, face, method, work) with work = samples per texel for
    'sampled' levels (those with n.l > 0) or source texels per texel for 'direct' ones."""
    rows = []
    for level, roughness in enumerate(roughness_of_levels(levels)[1:], start=1):
        alpha = roughness * roughness
        n = max(1, size >> level)
        direct, m = level_method(n, alpha, source_size)
        work = 6 * m * m if direct else sample_set(alpha, samples, source_size, 16.0)[0].shape[0]
        rows.append((roughness, n, "direct" if direct else "sampled", work))
    return rows


def largest_face(size=SPECULAR_SIZE, source_size=None):
    """The largest cube face prefiltering a chain of face `size` resamples the source onto
    (split_environment's `full`): what load_environment's working_size needs."""
    return max(size, source_size or MAX_SOURCE_SIZE, MOMENT_SIZE)


def check_options(size, levels):
    if size < 1 or size & (size - 1) or size > MAX_SIZE:
        raise UsageError(f"--size {size} is not a power of two from 1 to {MAX_SIZE}")
    max_levels = int(math.log2(size)) + 1
    if not 1 <= levels <= max_levels:
        raise UsageError(f"--levels {levels} does not fit a {size} face: use 1 to {max_levels} "
                         f"(each level halves the face)")


def default_source_size(env, size=SPECULAR_SIZE):
    """Face of the residual pyramid the sampled levels read: about the input's resolution
    (a quarter of a latlong's width), but no finer than half the chain's face (at least 128),
    which is all the narrowest sampled lobe's samples reach (their lods are >= 1 there)."""
    width = env.pixels.shape[1] if env.kind == "latlong" else 4 * env.pixels.shape[1]
    return int(min(MAX_SOURCE_SIZE, max(16, 2 ** int(math.log2(max(1, width // 4)))),
                   max(SPLIT_SIZE, size // 2)))


@dataclass
class Split:
    """An environment prepared for prefiltering. `full` is the environment area-resampled
    onto a 'gl' cube in the world frame (level 0 is this cube, reduced); from it, the
    residual (luminance at most the hot threshold) as a cube pyramid for the sampled levels,
    the hot texels as points, and energy mips of the whole environment for the direct
    levels."""
    pyramid: list            # [(6, m, m, 3), ...] of the residual, from source_size down to 1
    hot_dirs: np.ndarray     # (M, 3) world directions
    hot_energy: np.ndarray   # (M, 3) radiance x solid angle
    weights: np.ndarray      # luminance weights of the colour space
    full: np.ndarray = None  # (6, n, n, 3) the whole environment on the 'gl' lattice
    source: Source = None    # what `full` was resampled from (for other lattices)
    _mips: dict = None

    def level0(self, size, lattice="gl"):
        """Level 0 (alpha = 0, the environment itself) of face `size` on `lattice`, area-
        resampled from the whole source: the hot/residual split plays no part in it."""
        if lattice == "gl" and size == self.full.shape[1]:
            return self.full
        return to_cube(self.source, size, lattice)

    def mip_points(self, m):
        """The whole environment's m x m energy mip as points (energy_mips)."""
        if self._mips is None or m not in self._mips:
            faces = reduce_cube(self.full, max(m, min(MOMENT_SIZE, self.full.shape[1])))
            self._mips = energy_mips(faces, self.weights, [1 << k for k in range(13)])
        return self._mips[m]

    def points(self, alpha, exponent=0):
        """Hot points merged into clusters much smaller than the lobe (a tenth of its width
        across, alpha/8 for GGX), energies divided by C(alpha)."""
        dirs, energy = cluster_points(self.hot_dirs, self.hot_energy, self.weights,
                                      lobe_width(alpha, exponent) / 10.0)
        return dirs, energy / normalisation(alpha, exponent=exponent)

    def hot_tree(self, alpha, near=NEAR_LOBES, exponent=0):
        """The clusters of points() in a tree for hot_sum: (node directions, energies, cosine
        of the opening angle, first and last child, index of the first top node, the stack
        size a walk needs). Leaves are the clusters; each level above groups the one below into
        cube-grid cells 4x wider, the first about near/6 lobe widths across. A node counts as
        one point (its luminance-weighted centre) when r is farther from it than `near` lobe
        widths and than OPENING times its radius, each plus its radius (the error is second
        order in radius/distance and falls on the far nodes' small part); nearer, its children
        count. near = inf: every cluster one by one."""
        dirs, energy = self.points(alpha, exponent)
        return point_tree(dirs, energy, self.weights, lobe_width(alpha, exponent), near)


def no_points():
    """An empty tree for hot_sum."""
    z = np.zeros((0, 3))
    return z, z.copy(), np.zeros(0), np.zeros(0, np.int64), np.zeros(0, np.int64), 0, 1


def point_tree(dirs, energy, weights, width, near=NEAR_LOBES):
    """Split.hot_tree of points (dirs, energy) for a lobe `width` radians wide."""
    count = len(dirs)
    if count == 0:
        return no_points()
    levels = [[dirs, energy, np.zeros(count), np.full(count, -1), np.full(count, -1)]]
    if math.isfinite(near):
        cell = near * width / 6.0
        offset = 0
        while len(levels[-1][0]) > 6 and cell < 4.0:
            child = levels[-1]
            d, e, inverse = _group(child[0], child[1], weights, grid_for(cell))
            cell *= 4.0
            if len(d) == len(child[0]):          # nothing merged at this width: wider
                continue
            order = np.argsort(inverse, kind="stable")     # children contiguous per parent
            child[:] = [a[order] for a in child]
            inverse = inverse[order]
            counts = np.bincount(inverse, minlength=len(d))
            last = np.cumsum(counts) + offset
            radius = np.zeros(len(d))
            angle = np.arccos(np.clip(np.sum(child[0] * d[inverse], 1), -1.0, 1.0))
            np.maximum.at(radius, inverse, angle + child[2])
            offset += len(child[0])
            levels.append([d, e, radius, last - counts, last])
    n_dirs, n_energy, radius, first, last = (np.concatenate(column) for column in zip(*levels))
    opening = np.maximum(near * width, OPENING * radius) + radius
    cos_open = np.where(opening >= math.pi, -2.0, np.cos(np.minimum(opening, math.pi)))
    children = int(max(1, (last - first).max(initial=0)))
    return (np.ascontiguousarray(n_dirs), np.ascontiguousarray(n_energy), cos_open,
            first.astype(np.int64), last.astype(np.int64), len(n_dirs) - len(levels[-1][0]),
            len(levels) * children + 1)


def clamped_source(env, clamp, weights):
    """`env` as a Source, its luminance (`weights`) clamped to `clamp` when given (--clamp)."""
    pixels = env.pixels
    if clamp is not None:
        if not clamp > 0:
            raise UsageError(f"--clamp {clamp} must be a positive luminance")
        lum = np.tensordot(pixels, weights.astype(np.float32), axes=([-1], [0]))
        pixels = (pixels * np.minimum(1.0, clamp / np.maximum(lum, 1e-30))[..., None]).astype(np.float32)
    return Source(env.kind, pixels, env.lattice, env.frame)


def split_environment(env, size, source_size, clamp=None):
    """The Split of `env` for a chain of face `size` sampling a residual of `source_size`:
    one area resampling of the whole environment onto a cube of the larger of the two (and of
    MOMENT_SIZE), split at source_size into the residual and the hot texels."""
    weights = luminance_weights(env.colour_space)
    source = clamped_source(env, clamp, weights)
    full = to_cube(source, max(size, source_size, MOMENT_SIZE))
    residual, hot_dirs, hot_energy = split_hot(reduce_cube(full, source_size), weights)
    pyramid = cube_pyramid(residual)
    return Split(pyramid, hot_dirs, hot_energy, weights, full, source)


def check_prefilter_options(env, size, levels, samples, source_size):
    """Defaults filled in and checked: (levels, samples, source_size)."""
    levels = default_levels(size) if levels is None else levels
    check_options(size, levels)
    samples = DEFAULT_SAMPLES if samples is None else samples
    if not 1 <= samples <= 1 << 20:
        raise UsageError(f"--samples {samples} is out of range 1..1048576")
    source_size = default_source_size(env, size) if source_size is None else source_size
    if source_size < 1 or source_size & (source_size - 1) or source_size > 4096:
        raise UsageError(f"--source-size {source_size} is not a power of two from 1 to 4096")
    return levels, samples, source_size


def accurate_level(split, n, lattice, alpha, samples, source_size, pyr, progress=None, level=0,
                   exponent=0):
    """One level of face n at alpha (or of Phong's exponent): direct sums over an energy mip
    of the whole environment for wide lobes, filtered importance sampling of the residual
    pyramid plus the hot points for narrow ones."""
    code = lattice_code(lattice)
    direct, m = level_method(n, alpha, source_size, exponent)
    if direct:
        src_dirs, src = split.mip_points(direct_mip_size(n, m, split.full.shape[1]))
    else:
        s_dirs, s_nol, s_lod = sample_set(alpha, samples, source_size,
                                          float(len(split.pyramid) - 1), exponent)
        tree = split.hot_tree(alpha, exponent=exponent)
    faces = []
    for face in range(6):      # in chunks, so an interrupt or a progress bar gets a turn
        if direct:
            dirs = texel_directions(np.arange(face * n * n, (face + 1) * n * n), n, lattice)
            faces.append(direct_at(dirs, src_dirs, src, alpha, exponent).astype(np.float32)
                         .reshape(1, n, n, 3))
        else:
            out = np.empty((1, n, n, 3), np.float32)
            for_rows(_prefilter_rows, n, n, code, face, s_dirs, s_nol, s_lod, *pyr, *tree,
                     float(alpha), float(exponent), out[0])
            faces.append(out)
        if progress:
            progress(level, face + 1, 6)
    return np.concatenate(faces)


def direct_mip_size(n, m, finest):
    """The finest energy mip (at least m, at most 4 m, `finest` and MOMENT_SIZE) a direct
    level of face n can sum within FINER_BUDGET."""
    top = min(finest, MOMENT_SIZE, 4 * m)
    while 2 * m <= top and 6 * n * n * 3 * (2 * m) ** 2 <= FINER_BUDGET:
        m *= 2
    return min(m, top)


def phong_exponents(levels):
    """cmft's `phongbrdf` mapping (SPEC.md): level i of L holds exponent 2^(10 g + 1),
    g = 1 - i/(L-1) (2048 at level 0, 2 at the last)."""
    return [float(2.0 ** (CMFT_GLOSS_SCALE * (1.0 - (i / (levels - 1) if levels > 1 else 0.0))
                          + CMFT_GLOSS_BIAS)) for i in range(levels)]


def check_lobe(lobe, exponents, levels):
    """(lobe, exponents per level or None) checked: 'ggx', or 'phong' with `exponents`
    (default phong_exponents) of positive values, one per level."""
    if lobe not in LOBES:
        raise UsageError(f"--lobe {lobe!r}: use one of {', '.join(LOBES)}")
    if lobe == "ggx":
        if exponents is not None:
            raise UsageError("--phong-exponents goes with --lobe phong")
        return lobe, None
    exponents = phong_exponents(levels) if exponents is None else [float(n) for n in exponents]
    if len(exponents) != levels or not all(0 < n <= 1e6 for n in exponents):
        raise UsageError(f"--phong-exponents: {levels} exponents above 0 (at most 1e6), one per "
                         f"level, not {','.join(f'{n:g}' for n in exponents)}")
    return lobe, exponents


def prefilter_environment(env, size=SPECULAR_SIZE, levels=None, samples=None, source_size=None,
                          clamp=None, progress=None, lattice="gl", roughness=None, lobe="ggx",
                          exponents=None):
    """The specular mip chain of `env` in the world frame: a list of (6, n, n, 3) float32 on
    `lattice`, level i holding perceptual roughness i/(L-1) (or roughness[i], to make another
    baker's convention); with lobe='phong', level i holds the normalised Phong lobe of
    exponents[i] (default cmft's phongbrdf mapping, phong_exponents), level 0 included.
    progress(level, done_faces, total_faces) is called between chunks of work."""
    levels, samples, source_size = check_prefilter_options(env, size, levels, samples, source_size)
    lobe, exponents = check_lobe(lobe, exponents, levels)
    if lobe == "phong":
        # the residual pyramid resolves the narrowest lobe (n = 2048: 1.5 degrees; texels a
        # third of it across), which GGX's chains leave to level 0's exact resampling
        source_size = max(source_size, min(MAX_SOURCE_SIZE, direct_source_size(0.0, max(exponents))))
    lattice_code(lattice)
    split = split_environment(env, size, source_size, clamp)
    pyr = pad_pyramid(split.pyramid)
    if lobe == "phong":
        chain = []
        for level, exponent in enumerate(exponents):
            chain.append(accurate_level(split, max(1, size >> level), lattice, 0.0, samples,
                                        source_size, pyr, progress, level, exponent))
        return chain
    chain = [split.level0(size, lattice)]
    if progress:
        progress(0, 6, 6)
    roughness = roughness_of_levels(levels) if roughness is None else roughness
    for level, r in enumerate(roughness[1:levels], start=1):
        chain.append(accurate_level(split, max(1, size >> level), lattice, r * r,
                                    samples, source_size, pyr, progress, level))
    return chain


def prefilter_directions(env, levels, size=SPECULAR_SIZE, samples=None, source_size=None,
                         clamp=None, progress=None):
    """P(r) at given world directions instead of a cube's texels, for an engine whose map is
    not a cube (PlayCanvas's equirect atlas): `levels` a list of (directions (K, 3), perceptual
    roughness > 0); returns a list of (K, 3) float32. Each level is computed as
    prefilter_environment computes a level of a chain whose face has about as many texels
    (6 n^2 = K) and whose level 0 is `size`: direct sums for wide lobes, sampling plus the hot
    points for narrow ones. progress(level, 1, 1) after each."""
    _, samples, source_size = check_prefilter_options(env, size, 1, samples, source_size)
    split = split_environment(env, size, source_size, clamp)
    pyr = pad_pyramid(split.pyramid)
    out = []
    for level, (dirs, roughness) in enumerate(levels):
        if not roughness > 0:
            raise ValueError("prefilter_directions computes lobes (roughness > 0); level 0 is "
                             "the environment resampled")
        alpha = roughness * roughness
        dirs = np.ascontiguousarray(np.asarray(dirs, np.float64).reshape(-1, 3))
        n = max(1, int(round(math.sqrt(dirs.shape[0] / 6.0))))
        direct, m = level_method(n, alpha, source_size)
        if direct:
            src_dirs, src = split.mip_points(direct_mip_size(n, m, split.full.shape[1]))
            values = direct_at(dirs, src_dirs, src, alpha, 0.0)
        else:
            s_dirs, s_nol, s_lod = sample_set(alpha, samples, source_size,
                                              float(len(split.pyramid) - 1))
            values = np.empty((dirs.shape[0], 3))
            for_rows(_prefilter_at_rows, dirs.shape[0], dirs, s_dirs, s_nol, s_lod, *pyr,
                     *split.hot_tree(alpha), alpha, 0.0, values)
        out.append(values.astype(np.float32))
        if progress:
            progress(level, 1, 1)
    return out


def chain_description(levels, lobe="ggx", exponents=None, size=SPECULAR_SIZE):
    """(file attributes, manifest level records) saying what each level of a chain holds."""
    lobe, exponents = check_lobe(lobe, exponents, levels)
    if lobe == "phong":
        attributes = {"envbake:kind": "Phong prefiltered specular (normalised (r.l)^n lobes)",
                      "envbake:lobe": "phong",
                      "envbake:phong_exponents": ",".join(f"{n:.6g}" for n in exponents)}
        records = [{"level": i, "face_size": max(1, size >> i), "exponent": n}
                   for i, n in enumerate(exponents)]
        return attributes, records
    roughness = roughness_of_levels(levels)
    attributes = {"envbake:kind": "GGX prefiltered specular (split-sum first factor)",
                  "envbake:roughness": ",".join(f"{r:.6g}" for r in roughness),
                  "envbake:alpha": "perceptual roughness squared"}
    records = [{"level": i, "face_size": max(1, size >> i), "roughness": r, "alpha": r * r}
               for i, r in enumerate(roughness)]
    return attributes, records
