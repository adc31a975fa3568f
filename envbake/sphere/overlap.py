"""Exact area averages of a latlong over the texels of a cube map (level 0, `convert`).

A cube texel A holds (1/|A|) integral_A L dw. In the latlong's equal-area coordinates
(phi = atan2(x, -z), y = cos theta), dw = dphi dy, so a latlong texel is the rectangle
[phi_c, phi_c+1] x [Y_r+1, Y_r], and A is the region between two curves,

    A = { phi_a <= phi <= phi_b,  lo(phi) <= y <= hi(phi) },

once A is cut into pieces (at its face's axes and, on the pole faces, at its corners). Every
edge of a cube texel is a great circle, and a great circle off the poles is, in these
coordinates,

    +--------------------------------------------------------------------+
    |  y = sigma f_a(x),   f_a(x) = cos x / sqrt(cos^2 x + a^2),           |
    |  x = |phi - phi_n|:  integral f_a dx = asin(sin x / sqrt(1 + a^2)),  |
    |                      f_a(x) = Y  <=>  cos x = Y a / sqrt(1 - Y^2)    |
    +--------------------------------------------------------------------+

(a side face's edge t = t0: a = 1/|t0|, sigma = -sign t0, phi_n the face's centre; a pole
face's edge at distance a from its centre: sigma = +-1, phi_n the direction of the edge's
normal). So the overlap of a piece with a latlong texel is closed-form: with
clip(v) = min(max(v, Ylo), Yhi) = min(v, Yhi) - min(v, Ylo) + Ylo,

    +------------------------------------------------------------------+
    |  |A n B| = [J_hi(Yhi) - J_lo(Yhi)] - [J_hi(Ylo) - J_lo(Ylo)],      |
    |  J_g(Y) = integral over the column of min(g(phi), Y) dphi          |
    +------------------------------------------------------------------+

(box_weights: the latlong's texels as constant over their area). Where the latlong is
coarser than the cube, a texel averages the bilinear interpolant instead (bilinear_weights):
exact in y (between row centres the interpolant is linear in theta, and
integral (theta - c) sin theta dtheta = sin theta - (theta - c) cos theta), 3-point
Gauss-Legendre in phi between column centres, where the integrand is smooth.

The weights depend only on the geometry: they are computed for one texel of each orbit of the
symmetries the latlong and the cube share (orbits: up to 16) and applied to every texel by one
small kernel (apply_orbits). The texels' pieces and the bilinear weights are vectorised
numpy; the box overlaps are one small kernel (_box_entries): both kernels compile in about a
second.
"""
import math
from functools import lru_cache

import numpy as np
from numba import njit

from ..config import NJIT
from .geometry import FACE_BASIS

# the latlong phi of each side face's centre (+X, -X, +Z, -Z); along s, phi = centre - atan(s)
SIDE_CENTRE = np.array([math.pi / 2, -math.pi / 2, 0.0, 0.0, math.pi, 0.0])
GAUSS_X = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
GAUSS_W = np.array([5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])


def ragged(counts):
    """(group, local): for groups of `counts` elements laid end to end, each element's group
    and its index within the group."""
    counts = np.asarray(counts, np.int64)
    group = np.repeat(np.arange(counts.size), counts)
    return group, np.arange(group.size) - (np.cumsum(counts) - counts)[group]


# --------------------------------------------------------------------------- the curves

def curve(sigma, a, x):
    """y = sigma f_a(x) for x in [0, pi/2] (a = 0: the constant sigma; sigma = 0: y = 0)."""
    c = np.cos(x)
    flat = (sigma == 0) | (a == 0)
    return np.where(flat, sigma, sigma * c / np.sqrt(c * c + np.where(flat, 1.0, a * a)))


# --------------------------------------------------------------------------- texels into pieces

PIECE_FIELDS = 9     # texel, phi_a, phi_b, hi (sigma, a, phi_n), lo (sigma, a, phi_n)


def _rows(texel, phi0, phi1, hi_sigma, hi_a, hi_n, lo_sigma, lo_a, lo_n):
    """Pieces as (K, 9) rows, phi_a <= phi_b."""
    return np.stack(np.broadcast_arrays(texel, np.minimum(phi0, phi1), np.maximum(phi0, phi1),
                                        hi_sigma, hi_a, hi_n, lo_sigma, lo_a, lo_n), 1)


def _side_pieces(texel, face, s0, s1, t0, t1):
    """Side faces: phi = centre - atan(s), the edges t = t0 (hi) and t = t1 (lo) curves of
    a = 1/|t|, sigma = -sign t; a texel straddling s = 0 is cut there."""
    centre = SIDE_CENTRE[face]
    curves = []
    for t in (t0, t1):
        curves += [-np.sign(t), np.where(t == 0, 0.0, 1.0 / np.where(t == 0, 1.0, np.abs(t))), centre]
    split = (s0 < 0) & (s1 > 0)
    out = [_rows(texel, centre - np.arctan(s0), centre - np.arctan(np.where(split, 0.0, s1)), *curves)]
    if split.any():
        out.append(_rows(texel, centre, centre - np.arctan(s1), *curves)[split])
    return out


def _pole_pieces(texel, face, s0, s1, t0, t1):
    """Pole faces: each quadrant's part of a texel (|s| in [a0, a1], |t| in [b0, b1]) walked
    by the angle beta' from its |s| axis, phi = phi_q + kappa beta', cut at the near and far
    corners. Nearest the pole the ray leaves the later of the near edges and meets the sooner
    of the far edges, y = f_a of the angle from each edge's normal."""
    out = []
    for quadrant in range(4):
        es = 1.0 if quadrant % 2 == 0 else -1.0
        et = 1.0 if quadrant < 2 else -1.0
        a0 = np.maximum(es * (s0 if es > 0 else s1), 0.0)
        a1 = es * (s1 if es > 0 else s0)
        b0 = np.maximum(et * (t0 if et > 0 else t1), 0.0)
        b1 = et * (t1 if et > 0 else t0)
        present = (a1 > a0) & (b1 > b0)
        if not present.any():
            continue
        a0, a1, b0, b1, top, tex = (v[present] for v in (a0, a1, b0, b1, face == 2, texel))
        sign = np.where(top, 1.0, -1.0)
        kappa = np.where(top, es * et, -es * et)
        phi_q = 0.5 * math.pi + sign * et * 0.5 * math.pi * (1.0 - es)
        quarter = phi_q + kappa * 0.5 * math.pi
        start = np.arctan2(b0, a1)
        near = np.where((a0 > 0) | (b0 > 0), np.arctan2(b0, a0), start)
        far = np.arctan2(b1, a1)
        cuts = (start, np.minimum(near, far), np.maximum(near, far), np.arctan2(b1, a0))
        one = np.ones_like(start)
        for lo_b, hi_b in zip(cuts[:-1], cuts[1:]):
            keep = hi_b > lo_b
            mid = 0.5 * (lo_b + hi_b)
            near_s = curve(one, a0, mid) <= curve(one, b0, 0.5 * math.pi - mid)
            far_s = curve(one, a1, mid) >= curve(one, b1, 0.5 * math.pi - mid)
            near_edge = (sign, np.where(near_s, a0, b0), np.where(near_s, phi_q, quarter))
            far_edge = (sign, np.where(far_s, a1, b1), np.where(far_s, phi_q, quarter))
            # top: hi is the near edge; bottom (y = -f_a): hi is the far edge
            hi = [np.where(top, n, f) for n, f in zip(near_edge, far_edge)]
            lo = [np.where(top, f, n) for n, f in zip(near_edge, far_edge)]
            out.append(_rows(tex, phi_q + kappa * lo_b, phi_q + kappa * hi_b, *hi, *lo)[keep])
    return out


def texel_pieces(faces, s0, s1, t0, t1):
    """The pieces of cube texels (face rectangles [s0, s1] x [t0, t1], 'gl' coordinates) in
    texel order: (M, 9) rows (texel, phi_a, phi_b, hi curve, lo curve), each curve monotone
    over its piece."""
    faces = np.asarray(faces)
    texel = np.arange(faces.size, dtype=np.float64)
    out = [np.zeros((0, PIECE_FIELDS))]
    for pick, make in (((faces != 2) & (faces != 3), _side_pieces), ((faces == 2) | (faces == 3), _pole_pieces)):
        if pick.any():
            out += make(texel[pick], faces[pick], s0[pick], s1[pick], t0[pick], t1[pick])
    pieces = np.concatenate(out)
    return pieces[np.argsort(pieces[:, 0], kind="stable")]


def _columns(pieces, phase, delta, offset):
    """(piece index, column c, p0, p1): each piece cut at the latlong's lines
    phi = phase + (c + offset) delta (offset 0: texel edges; 1/2: texel centres)."""
    first = np.floor((pieces[:, 1] - phase) / delta - offset).astype(np.int64)
    last = np.ceil((pieces[:, 2] - phase) / delta - offset).astype(np.int64)
    group, local = ragged(np.maximum(last - first, 1))
    c = first[group] + local
    p0 = np.maximum(pieces[group, 1], phase + (c + offset) * delta)
    p1 = np.minimum(pieces[group, 2], phase + (c + offset + 1.0) * delta)
    keep = p1 > p0
    return group[keep], c[keep], p0[keep], p1[keep]


# --------------------------------------------------------------------------- weights

def _curves(rows, p0, p1):
    """For each column piece [p0, p1] of a piece (rows: pieces), its hi (q = 0) and lo (q = 1)
    curves in their own coordinate x = |phi - phi_n|: (K, 2, 8) rows (sigma, x0, x1, g(x0),
    g(x1), F(x0), F(x1), a) with F = asin(k sin x), k = 1/sqrt(1 + a^2) (F = x when a = 0)."""
    out = np.empty((len(p0), 2, 8))
    for q in range(2):
        sigma, a, phi_n = rows[:, 3 + 3 * q], rows[:, 4 + 3 * q], rows[:, 5 + 3 * q]
        u, v = np.abs(p0 - phi_n), np.abs(p1 - phi_n)
        x0, x1 = np.minimum(u, v), np.minimum(np.maximum(u, v), 0.5 * math.pi)
        k = 1.0 / np.sqrt(1.0 + a * a)
        out[:, q] = np.stack([sigma, x0, x1, curve(sigma, a, x0), curve(sigma, a, x1),
                              np.where(a == 0, x0, np.arcsin(k * np.sin(x0))),
                              np.where(a == 0, x1, np.arcsin(k * np.sin(x1))), a], 1)
    return out


@njit(**NJIT)
def _box_entries(texels, columns, first, last, curves, height, texel, rows, cols, weight):
    """box_weights' loop over column pieces and their rows first .. last: D(r) = J_hi(Y_r) -
    J_lo(Y_r) at the row edges Y_r = cos(r pi / H), row r taking D(r) - D(r + 1), with

        J(Y) = integral over [x0, x1] of min(sigma f_a(x), Y)

    (curves: _curves). f_a decreases on [0, pi/2], so a curve crosses Y once at most, at
    cos x = Y a / sqrt(1 - Y^2); the part above Y counts Y, the rest the curve's integral.
    Fills texel, rows, cols, weight; returns the count (more than they hold: retry)."""
    end = 0
    for k in range(texels.shape[0]):
        previous = 0.0
        for r in range(first[k], last[k] + 2):
            y = math.cos(r * math.pi / height)
            d = 0.0
            for q in range(2):
                sigma, x0, x1, g0, g1, f0, f1, a = curves[k, q]
                if y <= g0 and y <= g1:
                    j = y * (x1 - x0)
                elif y >= g0 and y >= g1:
                    j = sigma * (f1 - f0)
                else:
                    ratio = y / sigma
                    cross = math.acos(min(1.0, ratio * a / math.sqrt(1.0 - ratio * ratio)))
                    cross = x0 if cross < x0 else (x1 if cross > x1 else cross)
                    f = math.asin(math.sin(cross) / math.sqrt(1.0 + a * a))
                    if sigma > 0.0:                # decreasing: above Y before the crossing
                        j = y * (cross - x0) + sigma * (f1 - f)
                    else:
                        j = sigma * (f - f0) + y * (x1 - cross)
                d += j if q == 0 else -j
            if r > first[k] and previous > d:
                if end < texel.shape[0]:
                    texel[end] = texels[k]
                    rows[end] = r - 1
                    cols[end] = columns[k]
                    weight[end] = previous - d
                end += 1
            previous = d
    return end


def box_weights(width, height, phase, faces, s0, s1, t0, t1):
    """The solid angles |A n B| of the latlong texels B (width x height, texel c's left edge
    at phi = phase + c 2 pi / width) in each cube texel A (faces, face rectangles in 'gl'
    coordinates): (texel, row, column, solid angle), in texel order, a latlong texel listed
    once per piece of A it falls in."""
    pieces = texel_pieces(faces, s0, s1, t0, t1)
    piece, c, p0, p1 = _columns(pieces, phase, 2.0 * math.pi / width, 0.0)
    curves = _curves(pieces[piece], p0, p1)
    top = np.maximum(curves[:, 0, 3], curves[:, 0, 4])
    bottom = np.minimum(curves[:, 1, 3], curves[:, 1, 4])
    first, last = (np.minimum((np.arccos(np.clip(y, -1.0, 1.0)) * (height / math.pi)).astype(np.int64),
                              height - 1) for y in (top, bottom))
    args = (pieces[piece, 0].astype(np.int64), c % width, first, last, curves, height)
    size = int((last - first + 1).sum())
    while True:
        out = (np.empty(size, np.int64), np.empty(size, np.int64), np.empty(size, np.int64),
               np.empty(size))
        count = _box_entries(*args, *out)
        if count <= size:
            return tuple(v[:count] for v in out)
        size = count


class _Angles:
    """Angles with their cosines and sines, so clipping one to another keeps its trig."""

    def __init__(self, theta, cos=None, sin=None):
        self.theta = theta
        self.cos = np.cos(theta) if cos is None else cos
        self.sin = np.sin(theta) if sin is None else sin

    def pick(self, other, mine):
        """Elementwise this angle where `mine`, else `other`."""
        return _Angles(np.where(mine, self.theta, other.theta), np.where(mine, self.cos, other.cos),
                       np.where(mine, self.sin, other.sin))

    def lower(self, other):
        return self.pick(other, self.theta <= other.theta)

    def upper(self, other):
        return self.pick(other, self.theta >= other.theta)


def _tent_integral(ta, tb, before, centre, after, h, height, r):
    """integral over theta in [ta, tb] of row r's tent times sin theta (_Angles): the tent
    rises from `before` (the centre of row r - 1) to `centre` and falls to `after`; the first
    row is 1 up to the north pole, the last down to the south pole. With
    integral (theta - foot) sin theta = sin theta - (theta - foot) cos theta."""
    def ramp(a, b, foot, rising):
        b = b.upper(a)
        lin = (b.sin - (b.theta - foot) * b.cos - a.sin + (a.theta - foot) * a.cos) / h
        return lin if rising else (a.cos - b.cos) - lin
    up = ramp(ta.upper(before), tb.lower(centre), before.theta, True)
    down = ramp(ta.upper(centre), tb.lower(after), centre.theta, False)
    north = ta.lower(centre).cos - tb.lower(centre).cos
    south = ta.upper(centre).cos - tb.upper(centre).cos
    return np.where(r == 0, north, up) + np.where(r == height - 1, south, down)


def bilinear_weights(width, height, phase, faces, s0, s1, t0, t1):
    """As box_weights, for the bilinear interpolant of the latlong (texel centres at
    (c + 1/2, r + 1/2), wrapping in phi, the end rows constant to the poles): the integral of
    each latlong texel's tent over A."""
    delta = 2.0 * math.pi / width
    h = math.pi / height
    pieces = texel_pieces(faces, s0, s1, t0, t1)
    piece, c, p0, p1 = _columns(pieces, phase, delta, 0.5)
    rows = pieces[piece]
    half = 0.5 * (p1 - p0)
    phi = p0[:, None] + half[:, None] * (1.0 + GAUSS_X)          # (K, 3) nodes
    hi = curve(rows[:, 3, None], rows[:, 4, None],
               np.minimum(np.abs(phi - rows[:, 5, None]), 0.5 * math.pi))
    lo = curve(rows[:, 6, None], rows[:, 7, None],
               np.minimum(np.abs(phi - rows[:, 8, None]), 0.5 * math.pi))
    top, bottom = np.clip(np.maximum(hi, lo), -1.0, 1.0), np.clip(lo, -1.0, 1.0)
    ta = _Angles(np.arccos(top), top, np.sqrt(1.0 - top * top))
    tb = _Angles(np.arccos(bottom), bottom, np.sqrt(1.0 - bottom * bottom))
    alpha = (phi - phase) / delta - 0.5 - c[:, None]
    # the rows whose tents reach [ta, tb] of any node
    first = np.clip(np.floor(ta.theta.min(1) / h - 0.5).astype(np.int64), 0, height - 1)
    last = np.clip(np.ceil(tb.theta.max(1) / h - 0.5).astype(np.int64), 0, height - 1)
    span, local = ragged(last - first + 1)
    r = first[span] + local
    centres = _Angles((np.arange(-1, height + 1) + 0.5) * h)         # rows -1 .. H
    row = [_Angles(*(v[r + k, None] for v in (centres.theta, centres.cos, centres.sin)))
           for k in (0, 1, 2)]
    tents = _tent_integral(_Angles(ta.theta[span], ta.cos[span], ta.sin[span]),
                           _Angles(tb.theta[span], tb.cos[span], tb.sin[span]), *row, h, height,
                           r[:, None])
    nodes = tents * (half[span, None] * GAUSS_W)
    left = (nodes * (1.0 - alpha[span])).sum(1)
    right = (nodes * alpha[span]).sum(1)
    texel = np.repeat(rows[span, 0].astype(np.int64), 2)
    cols = np.stack([c[span] % width, (c[span] + 1) % width], 1).reshape(-1)
    w = np.stack([left, right], 1).reshape(-1)
    keep = w > 0
    return texel[keep], np.repeat(r, 2)[keep], cols[keep], w[keep]


# --------------------------------------------------------------------------- symmetries

# The 16 symmetries g = R^k Mx^m My^f (R: a quarter turn about +Y taking phi to phi + pi/2,
# (x, y, z) -> (-z, y, x); Mx: x -> -x, phi -> -phi; My: y -> -y, theta -> pi - theta) map
# every cube lattice onto itself, and a latlong's texels onto its texels when the shifts of
# its columns are whole: column c goes to (+-c + shift) mod width, row r to r or H - 1 - r.
QUARTER = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
OPS = [(k, m, f) for f in range(2) for m in range(2) for k in range(4)]
IDENTITY_OP, FLIP_Y_OP = OPS.index((0, 0, 0)), OPS.index((0, 0, 1))


def op_matrix(k, m, f):
    return (np.linalg.matrix_power(QUARTER, k) @ np.diag([-1.0 if m else 1.0, 1.0, 1.0])
            @ np.diag([1.0, -1.0 if f else 1.0, 1.0]))


def face_map(matrix):
    """For each face: (image face, swap, sign_s, sign_t) of the signed permutation `matrix`,
    which takes the face's (s, t) to (sign_s s, sign_t t) on the image face, or, swapped,
    to image s = sign_t t, image t = sign_s s."""
    out = np.zeros((6, 4), np.int64)
    for face in range(6):
        axis, s_axis, t_axis = (matrix @ v for v in FACE_BASIS[face])
        image = next(f for f in range(6) if np.allclose(FACE_BASIS[f, 0], axis))
        s_img, t_img = FACE_BASIS[image, 1], FACE_BASIS[image, 2]
        swap = abs(s_axis @ s_img) < 0.5
        out[face] = (image, swap, round(s_axis @ (t_img if swap else s_img)),
                     round(t_axis @ (s_img if swap else t_img)))
    return out


def map_texels(fmap, n, face, i, j):
    """The image (face, i, j) of texels under a face_map, on a lattice whose face edges are
    symmetric (index i mirrors to n - 1 - i)."""
    image, swap, ss, st = (fmap[face, q] for q in range(4))
    i2 = np.where(ss > 0, i, n - 1 - i)
    j2 = np.where(st > 0, j, n - 1 - j)
    return image, np.where(swap == 1, j2, i2), np.where(swap == 1, i2, j2)


def column_maps(width, phase):
    """Per op: (sign, shift) of its latlong column map c -> (sign c + shift) mod width, or
    None where the op does not take the latlong's columns (left edges at phase + c 2 pi /
    width) onto columns."""
    maps = []
    for k, m, _ in OPS:
        shift = k * width / 4.0
        if m:                      # -(phase + (c + 1) delta) + k pi/2 = phase + c' delta
            shift += -phase * width / math.pi - 1.0
        whole = round(shift)
        maps.append((-1 if m else 1, whole % width) if abs(shift - whole) < 1e-9 else None)
    return maps


@lru_cache(maxsize=None)
def _face_map(g):
    return face_map(op_matrix(*OPS[g]))


def _block(face, cols, rows, lower=False):
    """Texels (face, i, j) for i in cols, j in rows (with lower: only j <= i)."""
    i, j = (a.ravel() for a in np.meshgrid(cols, rows))
    keep = j <= i if lower else np.ones(i.size, bool)
    return np.stack([np.full(keep.sum(), face), i[keep], j[keep]], 1)


def orbits(n, width, phase):
    """(reps, maps): texels (face, i, j) one per orbit, and the symmetries to apply to them,
    rows (face map of op_matrix as face_map gives it (24), column sign, column shift, row
    flip): all 16 when the latlong has them (its width a multiple of 4, its columns symmetric
    about phi = 0 after the phase), else y -> -y alone (and the identity)."""
    columns = column_maps(width, phase)
    upper = np.arange(n // 2, n)
    if all(mp is not None for mp in columns):
        reps = np.concatenate([_block(5, upper, upper), _block(2, upper, upper, lower=True)])
        used = range(len(OPS))
    else:
        every = np.arange(n)
        reps = np.concatenate([_block(f, every, upper) for f in (0, 1, 4, 5)] + [_block(2, every, every)])
        used = (IDENTITY_OP, FLIP_Y_OP)
    maps = np.array([list(_face_map(g).ravel()) + [columns[g][0], columns[g][1], OPS[g][2]]
                     for g in used], np.int64)
    return reps, maps


GATHER, SCATTER = 0, 1


@njit(**NJIT)
def apply_orbits(mode, reps, maps, indptr, rows, cols, weight, n, width, height, cube, latlong,
                 total, done):
    """The weights of each representative texel applied to every image t = op(rep) under
    the symmetries `maps` (orbits()), each texel once, in a fixed order (the same sums for any
    thread count): latlong texel (r, c) of an entry maps to (H - 1 - r if the op flips rows,
    (sign c + shift) mod W). GATHER: cube[t] = sum_e w_e latlong[mapped e]. SCATTER:
    total[mapped e] += (w_e cube[t], w_e). `done` (6 n^2) all False."""
    for k in range(reps.shape[0]):
        for g in range(maps.shape[0]):
            face = reps[k, 0]
            image, swap, ss, st = maps[g, 4 * face], maps[g, 4 * face + 1], maps[g, 4 * face + 2], \
                maps[g, 4 * face + 3]
            i = reps[k, 1] if ss > 0 else n - 1 - reps[k, 1]
            j = reps[k, 2] if st > 0 else n - 1 - reps[k, 2]
            t = (image * n + (i if swap else j)) * n + (j if swap else i)
            if done[t]:
                continue
            done[t] = True
            sign, shift, flip = maps[g, 24], maps[g, 25], maps[g, 26]
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            for e in range(indptr[k], indptr[k + 1]):
                r = height - 1 - rows[e] if flip else rows[e]
                c = sign * cols[e] + shift
                c = c - width if c >= width else (c + width if c < 0 else c)
                s = r * width + c
                w = weight[e]
                if mode == GATHER:
                    a0 += w * latlong[s, 0]
                    a1 += w * latlong[s, 1]
                    a2 += w * latlong[s, 2]
                else:
                    total[s, 0] += w * cube[t, 0]
                    total[s, 1] += w * cube[t, 1]
                    total[s, 2] += w * cube[t, 2]
                    total[s, 3] += w
            if mode == GATHER:
                cube[t, 0] = a0
                cube[t, 1] = a1
                cube[t, 2] = a2


def csr(texel, count):
    """indptr of entries in texel order, for `count` texels."""
    indptr = np.zeros(count + 1, np.int64)
    np.cumsum(np.bincount(texel, minlength=count), out=indptr[1:])
    return indptr
