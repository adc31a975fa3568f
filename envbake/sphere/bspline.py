"""The quadratic B-spline pyramid of a cube map, with cross-face filtering, and its exact
impulse response: pass 1 of Manson & Sloan's fast filtering ("Fast Filtering of Reflection
Probes", EGSR 2016, section 5), which the taps of pass 2 sample.

Each level halves the face. A coarse texel (i, j) of face f is the 4 x 4 neighbourhood of fine
texels 2i-1 .. 2i+2, 2j-1 .. 2j+2 under the quadratic B-spline's two-scale mask (1, 3, 3, 1)/8,
each texel also weighted by its solid angle omega, normalised:

    +--------------------------------------------------------------------------------+
    |  P_{k+1}[f, j, i] = sum_{a,b=0..3} m_a m_b omega_ab P_k[f, 2j-1+b, 2i-1+a]     |
    |                     / sum_{a,b} m_a m_b omega_ab,        m = (1, 3, 3, 1) / 8   |
    +--------------------------------------------------------------------------------+

Texels -1 and n lie on the neighbouring faces: each is the bilinear lookup of the face its
centre's direction falls on (the padding of sphere/resample.py), so the filter runs across cube
edges and the pyramid has no seams; a constant map stays that constant at every level. The four
corner texels of the padded face, whose centres' directions lie as near to two faces, are the
mean of those two faces' texels at that cube corner, so that the pyramid commutes with the 48
symmetries of the cube exactly. omega_ab is the texel's solid angle by a 3 x 3 Gauss-Legendre
rule of d(omega)/d(area) = (1 + s^2 + t^2)^(-3/2), which a float32 shader computes to 1e-7 (the
closed form, a difference of arctangents, loses 3 digits to cancellation on small texels).

Everything is linear in the level-0 texels, so each pyramid texel is a fixed weighting of
them: `impulse_response` computes it exactly, by running the two steps transposed (a coarse
weight scattered to its 4 x 4 fine texels, a border texel's weight to the four texels of its
bilinear lookup). A fit of pass 2's taps compares those responses with the GGX lobe.
"""
import functools
import math

import numpy as np
from numba import njit, prange

from ..config import NJIT, NJIT_PARALLEL
from .geometry import FACE_BASIS, direction_to_face, face_direction
from .resample import bilinear_footprint

MASK = np.array([1.0, 3.0, 3.0, 1.0]) / 8.0
# Gauss-Legendre nodes and weights on [0, 1], 3 points
GAUSS_NODES = np.array([0.5 - 0.5 * np.sqrt(0.6), 0.5, 0.5 + 0.5 * np.sqrt(0.6)])
GAUSS_WEIGHTS = np.array([5.0, 8.0, 5.0]) / 18.0


@njit(**NJIT)
def texel_solid_angle(x0, y0, h):
    """The solid angle of the face square [x0, x0 + h] x [y0, y0 + h] by the 3 x 3
    Gauss-Legendre rule of (1 + s^2 + t^2)^(-3/2) (relative error ~1e-9 at h = 1/8)."""
    total = 0.0
    for b in range(3):
        t = y0 + GAUSS_NODES[b] * h
        for a in range(3):
            s = x0 + GAUSS_NODES[a] * h
            q = 1.0 + s * s + t * t
            total += GAUSS_WEIGHTS[a] * GAUSS_WEIGHTS[b] / (q * math.sqrt(q))
    return total * h * h


@njit(**NJIT)
def corner_texel(face, corner_i, corner_j, other, n):
    """(row, column) on face `other` of its texel at the cube corner nearest to the corner
    (corner_i, corner_j in {0, n - 1}) of face `face`."""
    s = 1.0 if corner_i > 0 else -1.0
    t = 1.0 if corner_j > 0 else -1.0
    c = FACE_BASIS[face, 0] + s * FACE_BASIS[face, 1] + t * FACE_BASIS[face, 2]
    sc = c[0] * FACE_BASIS[other, 1, 0] + c[1] * FACE_BASIS[other, 1, 1] + c[2] * FACE_BASIS[other, 1, 2]
    tc = c[0] * FACE_BASIS[other, 2, 0] + c[1] * FACE_BASIS[other, 2, 1] + c[2] * FACE_BASIS[other, 2, 2]
    return (n - 1 if tc > 0 else 0), (n - 1 if sc > 0 else 0)


@njit(**NJIT)
def border_taps(n):
    """For each border texel of a padded n x n face (index k in the order faces, rows, columns
    of the (n+2)^2 grid, interior skipped): the 4 (face, row, column) texels and weights of
    its bilinear lookup (a corner: the two other faces' corner texels, 1/2 each). Returns
    (slot (6, n+2, n+2) -> k or -1, texels (K, 4, 3), weights (K, 4))."""
    p = n + 2
    slot = np.full((6, p, p), -1, np.int64)
    count = 6 * (p * p - n * n)
    texels = np.zeros((count, 4, 3), np.int64)
    weights = np.zeros((count, 4))
    k = 0
    for face in range(6):
        for jj in range(p):
            for ii in range(p):
                i, j = ii - 1, jj - 1
                if 0 <= i < n and 0 <= j < n:
                    continue
                slot[face, jj, ii] = k
                if (i < 0 or i >= n) and (j < 0 or j >= n):
                    ci, cj = min(max(i, 0), n - 1), min(max(j, 0), n - 1)
                    c = 0
                    for other in range(6):
                        axis = other // 2
                        if other == face or FACE_BASIS[face, 0, axis] != 0.0:
                            continue
                        # the two faces whose axes point along the face's corner
                        sign = 1.0 if other % 2 == 0 else -1.0
                        corner = (FACE_BASIS[face, 0, axis] + (1.0 if ci > 0 else -1.0) * FACE_BASIS[face, 1, axis]
                                  + (1.0 if cj > 0 else -1.0) * FACE_BASIS[face, 2, axis])
                        if corner * sign <= 0.0:
                            continue
                        row, col = corner_texel(face, ci, cj, other, n)
                        texels[k, c, 0] = other
                        texels[k, c, 1] = row
                        texels[k, c, 2] = col
                        weights[k, c] = 0.5
                        c += 1
                    k += 1
                    continue
                x, y, z = face_direction(face, 2.0 * (i + 0.5) / n - 1.0, 2.0 * (j + 0.5) / n - 1.0)
                f2, s2, t2 = direction_to_face(x, y, z)
                x0, x1, y0, y1, ax, ay = bilinear_footprint((s2 + 1.0) * 0.5 * n - 0.5,
                                                            (t2 + 1.0) * 0.5 * n - 0.5, n, n)
                corners = ((y0, x0, (1 - ax) * (1 - ay)), (y0, x1, ax * (1 - ay)),
                           (y1, x0, (1 - ax) * ay), (y1, x1, ax * ay))
                for c in range(4):
                    texels[k, c, 0] = f2
                    texels[k, c, 1] = corners[c][0]
                    texels[k, c, 2] = corners[c][1]
                    weights[k, c] = corners[c][2]
                k += 1
    return slot, texels, weights


@njit(**NJIT)
def mask_weights(n):
    """The normalised 4 x 4 weights m_a m_b omega_ab of every coarse texel of an n-face level:
    (6, n/2, n/2, 4, 4), [.., b, a] for fine texel (2j-1+b, 2i-1+a). The same for every face."""
    m = n // 2
    out = np.empty((m, m, 4, 4))
    for j in range(m):
        for i in range(m):
            total = 0.0
            for b in range(4):
                for a in range(4):
                    x0 = 2.0 * (2 * i - 1 + a) / n - 1.0
                    y0 = 2.0 * (2 * j - 1 + b) / n - 1.0
                    w = MASK[a] * MASK[b] * texel_solid_angle(x0, y0, 2.0 / n)
                    out[j, i, b, a] = w
                    total += w
            for b in range(4):
                for a in range(4):
                    out[j, i, b, a] /= total
    return out


@njit(**NJIT_PARALLEL)
def _pad(faces, slot, texels, weights):
    n = faces.shape[1]
    p = n + 2
    out = np.empty((6, p, p, faces.shape[3]), np.float32)
    for fj in prange(6 * p):
        face = fj // p
        jj = fj % p
        for ii in range(p):
            k = slot[face, jj, ii]
            for c in range(faces.shape[3]):
                if k < 0:
                    out[face, jj, ii, c] = faces[face, jj - 1, ii - 1, c]
                else:
                    acc = 0.0
                    for t in range(4):
                        acc += weights[k, t] * faces[texels[k, t, 0], texels[k, t, 1], texels[k, t, 2], c]
                    out[face, jj, ii, c] = acc
    return out


@njit(**NJIT_PARALLEL)
def _downsample(padded, w):
    m = w.shape[0]
    out = np.empty((6, m, m, padded.shape[3]), np.float32)
    for fj in prange(6 * m):
        face = fj // m
        j = fj % m
        for i in range(m):
            for c in range(padded.shape[3]):
                acc = 0.0
                for b in range(4):
                    for a in range(4):
                        acc += w[j, i, b, a] * padded[face, 2 * j + b, 2 * i + a, c]
                out[face, j, i, c] = acc
    return out


@functools.lru_cache(maxsize=16)
def step_tables(n):
    """(border_taps(n), mask_weights(n)): the same for every map of face n."""
    return border_taps(n), mask_weights(n)


def downsample(faces):
    """One pyramid step: (6, n, n, C) -> (6, n/2, n/2, C)."""
    (slot, texels, weights), mask = step_tables(faces.shape[1])
    return _downsample(_pad(np.ascontiguousarray(faces, np.float32), slot, texels, weights), mask)


def pyramid(level0, levels):
    """[level0, P_1, ..., P_{levels-1}], each (6, n >> k, n >> k, C) float32."""
    out = [np.ascontiguousarray(level0, np.float32)]
    for _ in range(1, levels):
        if out[-1].shape[1] < 2:
            raise ValueError("a B-spline pyramid level needs a face of at least 2 x 2 to halve")
        out.append(downsample(out[-1]))
    return out


@njit(**NJIT)
def _scatter_down(coarse, w, slot, texels, weights):
    """The transpose of one step: weights over the coarse texels (6, m, m) -> over the fine
    texels (6, 2m, 2m)."""
    m = coarse.shape[1]
    n = 2 * m
    fine = np.zeros((6, n, n))
    for face in range(6):
        for j in range(m):
            for i in range(m):
                g = coarse[face, j, i]
                if g == 0.0:
                    continue
                for b in range(4):
                    for a in range(4):
                        jj, ii = 2 * j + b, 2 * i + a            # padded coordinates
                        v = g * w[j, i, b, a]
                        k = slot[face, jj, ii]
                        if k < 0:
                            fine[face, jj - 1, ii - 1] += v
                        else:
                            for t in range(4):
                                fine[texels[k, t, 0], texels[k, t, 1], texels[k, t, 2]] += v * weights[k, t]
    return fine


def impulse_response(size, level, face, i, j):
    """The weights (6, size, size) over level-0 texels of pyramid texel (face, row j, column i)
    of `level`: that texel equals sum(weights * level0) for any level-0 map of face `size`."""
    m = size >> level
    g = np.zeros((6, m, m))
    g[face, j, i] = 1.0
    for k in range(level, 0, -1):
        n = size >> (k - 1)
        slot, texels, weights = border_taps(n)
        g = _scatter_down(g, mask_weights(n), slot, texels, weights)
    return g
