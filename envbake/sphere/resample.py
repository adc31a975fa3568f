"""Reprojection of environments between latlongs and cube maps, and the samplers of cube pyramids.

Every reprojection (specular level 0, `convert`, check's references) is an area average:
each output texel holds the source's radiance integrated over the texel's solid angle,
divided by that solid angle (SPEC.md), the source read

- as boxes (each texel constant over its area) where it has at least as many texels as the
  output: a cube on the output's lattice comes out as itself, a cube 2^k times larger as
  exact 2^k x 2^k means, a latlong by exact overlaps (overlap.py);
- as its bilinear interpolant where it has fewer: a coarse latlong exactly in theta and by
  Gauss-Legendre in phi (overlap.py), a coarse cube by sub-samples.

A latlong with more than MAX_SOURCE_RATIO (16) times the output's texels is first halved by
exact 2 x 2 means (downsample_latlong) until it has 4 to 16 times as many. Frames that are
symmetries of the cube (--up, --mirror, quarter turns) only relabel texels; a latlong takes
any turn about its axis exactly too (its columns shift). Anything else (a cube turned by another
angle, latlong to latlong) is sub-sampled: SUB_SAMPLES box or bilinear reads a texel side.

Cube maps on the 'gl' lattice are sampled through *padded* faces: each face carries a
one-texel border filled from its neighbours, so a bilinear lookup never has to leave its face
and there are no seams at cube edges. A stack of padded cube levels (a pyramid) is stored
flat, with per-level offsets and face sizes, so the same sampler serves one cube and a whole
mip chain.
"""
import itertools
import math
from collections import namedtuple
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache

import numba
import numpy as np
from numba import njit

from ..config import NJIT
from ..threads import for_rows
from . import overlap
from .geometry import (EXR_BASIS, FACE_BASIS, direction_to_face, direction_to_latlong,
                       directions_to_latlong, directions_to_texel, face_direction,
                       face_rect_solid_angle, texel_cells)


# --------------------------------------------------------------------------- samplers

@njit(**NJIT)
def sample_latlong(img, x, y, z):
    """Bilinear lookup of a latlong (H, W, 3) image: wraps in u, clamps at the poles."""
    h, w = img.shape[0], img.shape[1]
    u, v = direction_to_latlong(x, y, z)
    fx = u * w - 0.5 + w                  # >= 0, so int() is floor
    fy = min(max(v * h - 0.5, 0.0), h - 1.0)
    x0 = int(fx)
    ax = fx - x0
    x0 = x0 % w
    x1 = (x0 + 1) % w
    y0 = min(int(fy), h - 2) if h > 1 else 0
    ay = fy - y0 if h > 1 else 0.0
    y1 = min(y0 + 1, h - 1)
    out = np.empty(3)
    for c in range(3):
        out[c] = ((img[y0, x0, c] * (1.0 - ax) + img[y0, x1, c] * ax) * (1.0 - ay)
                  + (img[y1, x0, c] * (1.0 - ax) + img[y1, x1, c] * ax) * ay)
    return out[0], out[1], out[2]


@njit(**NJIT)
def sample_cube_face(pyr, offsets, sizes, level, face, sc, tc):
    """Bilinear lookup of level `level` of a flat padded cube pyramid at face coordinates."""
    n = sizes[level]
    p = n + 2
    # texel coordinates inside the padded face: centre of texel i is at i + 1
    fx = min(max((sc + 1.0) * 0.5 * n + 0.5, 0.0), n + 1.0)
    fy = min(max((tc + 1.0) * 0.5 * n + 0.5, 0.0), n + 1.0)
    x0 = min(int(fx), n)
    y0 = min(int(fy), n)
    ax = fx - x0
    ay = fy - y0
    i00 = offsets[level] + ((face * p + y0) * p + x0) * 3
    i01 = i00 + p * 3
    w00 = (1.0 - ax) * (1.0 - ay)
    w10 = ax * (1.0 - ay)
    w01 = (1.0 - ax) * ay
    w11 = ax * ay
    r = pyr[i00] * w00 + pyr[i00 + 3] * w10 + pyr[i01] * w01 + pyr[i01 + 3] * w11
    g = pyr[i00 + 1] * w00 + pyr[i00 + 4] * w10 + pyr[i01 + 1] * w01 + pyr[i01 + 4] * w11
    b = pyr[i00 + 2] * w00 + pyr[i00 + 5] * w10 + pyr[i01 + 2] * w01 + pyr[i01 + 5] * w11
    return r, g, b


@njit(**NJIT)
def sample_cube(pyr, offsets, sizes, level, x, y, z):
    """Bilinear lookup of level `level` of a flat padded cube pyramid at direction (x, y, z)."""
    face, sc, tc = direction_to_face(x, y, z)
    return sample_cube_face(pyr, offsets, sizes, level, face, sc, tc)


@njit(**NJIT)
def sample_cube_trilinear(pyr, offsets, sizes, lod, x, y, z):
    """Trilinear lookup between the two pyramid levels around `lod` (clamped to the chain)."""
    top = sizes.shape[0] - 1
    lod = min(max(lod, 0.0), float(top))
    m0 = int(lod)
    t = lod - m0
    face, sc, tc = direction_to_face(x, y, z)
    r, g, b = sample_cube_face(pyr, offsets, sizes, m0, face, sc, tc)
    if t > 0.0 and m0 < top:
        r1, g1, b1 = sample_cube_face(pyr, offsets, sizes, m0 + 1, face, sc, tc)
        r += (r1 - r) * t
        g += (g1 - g) * t
        b += (b1 - b) * t
    return r, g, b


@njit(**NJIT)
def bilinear_footprint(fx, fy, w, h):
    """The texels (x0, x1, y0, y1) and fractions (ax, ay) of a bilinear lookup of a w x h image
    at texel coordinates (fx, fy), the centre of texel (i, j) at (i, j), clamped to the edge."""
    fx = min(max(fx, 0.0), w - 1.0)
    fy = min(max(fy, 0.0), h - 1.0)
    x0 = min(int(fx), max(w - 2, 0))
    y0 = min(int(fy), max(h - 2, 0))
    return x0, min(x0 + 1, w - 1), y0, min(y0 + 1, h - 1), fx - x0, fy - y0


@njit(**NJIT)
def bilinear_clamped(img, fx, fy, c):
    """Bilinear lookup of channel c of an (h, w, C) image at texel coordinates (fx, fy), the
    centre of texel (i, j) at (i, j); clamped to the edge texels."""
    x0, x1, y0, y1, ax, ay = bilinear_footprint(fx, fy, img.shape[1], img.shape[0])
    top = img[y0, x0, c] * (1.0 - ax) + img[y0, x1, c] * ax
    bot = img[y1, x0, c] * (1.0 - ax) + img[y1, x1, c] * ax
    return top * (1.0 - ay) + bot * ay


@njit(**NJIT)
def _sample_face_clamped(faces, face, sc, tc):
    n = faces.shape[1]
    fx = (sc + 1.0) * 0.5 * n - 0.5
    fy = (tc + 1.0) * 0.5 * n - 0.5
    f = faces[face]
    out = np.empty(3)
    for c in range(3):
        out[c] = bilinear_clamped(f, fx, fy, c)
    return out


@njit(**NJIT)
def _pad_rows(row0, row1, faces, out, offset):
    """Rows row0 .. row1 - 1 (of 6 (n + 2), face by face) of _pad_into."""
    n = faces.shape[1]
    p = n + 2
    for fy in range(row0, row1):
        face = fy // p
        j = fy % p - 1
        for i in range(-1, n + 1):
            base = offset + ((face * p + j + 1) * p + i + 1) * 3
            if 0 <= i < n and 0 <= j < n:
                for c in range(3):
                    out[base + c] = faces[face, j, i, c]
            else:
                # the border texel's centre lies just past the edge; look it up on the face
                # that direction falls on
                sc = 2.0 * (i + 0.5) / n - 1.0
                tc = 2.0 * (j + 0.5) / n - 1.0
                x, y, z = face_direction(face, sc, tc)
                f2, s2, t2 = direction_to_face(x, y, z)
                v = _sample_face_clamped(faces, f2, s2, t2)
                for c in range(3):
                    out[base + c] = v[c]


def _pad_into(faces, out, offset):
    """Write faces (6, n, n, 3) with a one-texel border taken from the neighbouring faces
    into out (flat) from `offset`."""
    for_rows(_pad_rows, 6 * (faces.shape[1] + 2), faces, out, offset)


@njit(**NJIT)
def _downsample_cube_rows(row0, row1, faces, out):
    """Rows row0 .. row1 - 1 (of 6 (n/2), face by face) of downsample_cube into out."""
    n = faces.shape[1]
    m = n // 2
    for fj in range(row0, row1):
        face = fj // m
        j = fj % m
        for i in range(m):
            acc0 = 0.0
            acc1 = 0.0
            acc2 = 0.0
            wsum = 0.0
            for b in range(2):
                for a in range(2):
                    x0 = 2.0 * (2 * i + a) / n - 1.0
                    y0 = 2.0 * (2 * j + b) / n - 1.0
                    w = face_rect_solid_angle(x0, y0, x0 + 2.0 / n, y0 + 2.0 / n)
                    acc0 += w * faces[face, 2 * j + b, 2 * i + a, 0]
                    acc1 += w * faces[face, 2 * j + b, 2 * i + a, 1]
                    acc2 += w * faces[face, 2 * j + b, 2 * i + a, 2]
                    wsum += w
            out[face, j, i, 0] = acc0 / wsum
            out[face, j, i, 1] = acc1 / wsum
            out[face, j, i, 2] = acc2 / wsum


def downsample_cube(faces):
    """Halve a cube (6, n, n, 3), each output texel the exact-solid-angle-weighted mean of its
    2x2 texels: energy is kept exactly."""
    m = faces.shape[1] // 2
    out = np.empty((6, m, m, 3), np.float32)
    for_rows(_downsample_cube_rows, 6 * m, faces, out)
    return out


@njit(**NJIT)
def _downsample_latlong_rows(j0, j1, img, row0, height, out):
    """Output rows j0 .. j1 - 1 of downsample_latlong of rows row0 .. row0 + len(img) of a
    latlong `height` rows tall (row0 even): each output row depends on its two rows alone, so
    a strip of a file halves to the same bits as the whole image does."""
    w = img.shape[1] // 2
    for j in range(j0, j1):
        # row solid angles are proportional to cos(theta0) - cos(theta1)
        g = row0 + 2 * j
        wa = math.cos(math.pi * g / height) - math.cos(math.pi * (g + 1) / height)
        wb = math.cos(math.pi * (g + 1) / height) - math.cos(math.pi * (g + 2) / height)
        for i in range(w):
            for c in range(3):
                out[j, i, c] = (wa * (img[2 * j, 2 * i, c] + img[2 * j, 2 * i + 1, c])
                                + wb * (img[2 * j + 1, 2 * i, c] + img[2 * j + 1, 2 * i + 1, c])
                                ) / (2.0 * (wa + wb))


def downsample_latlong(img, row0=0, height=None):
    """Halve a latlong (H, W, 3): each output texel the solid-angle-weighted mean of its 2x2
    (energy kept exactly). For a strip of rows, row0 and height say where it lies."""
    img = np.ascontiguousarray(img, np.float32)
    out = np.empty((img.shape[0] // 2, img.shape[1] // 2, 3), np.float32)
    for_rows(_downsample_latlong_rows, out.shape[0], img, row0,
             img.shape[0] if height is None else height, out)
    return out


def pad_pyramid(levels):
    """Pack cube levels [(6, n, n, 3), ...] into a flat padded pyramid (pyr, offsets, sizes)."""
    sizes = np.array([lv.shape[1] for lv in levels], np.int64)
    counts = 6 * (sizes + 2) ** 2 * 3
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    pyr = np.empty(int(counts.sum()), np.float32)
    for lv, off in zip(levels, offsets):
        _pad_into(np.ascontiguousarray(lv, np.float32), pyr, off)
    return pyr, offsets, sizes


def cube_pyramid(faces, min_size=1):
    """Mip chain of a power-of-two cube, halving down to `min_size`: list of (6, n, n, 3)."""
    levels = [np.ascontiguousarray(faces, np.float32)]
    while levels[-1].shape[1] > min_size and levels[-1].shape[1] % 2 == 0:
        levels.append(downsample_cube(levels[-1]))
    return levels


def from_openexr_latlong(img):
    """An OpenEXR latlong (envmap = latlong, ImfEnvmap's LatLongMap: the centre looks down +Z,
    x = 0 and x = W-1 both lie on the seam, y = 0 and y = H-1 on the poles) bilinearly
    resampled onto envbake's latlong of the same size (cmft's: centre down -Z, samples at
    texel centres). Longitude: envbake's u is OpenEXR's x = ((u - 1/2) mod 1)(W - 1); latitude:
    v is y = v (H - 1)."""
    h, w = img.shape[:2]
    x = ((((np.arange(w) + 0.5) / w) - 0.5) % 1.0) * (w - 1)
    y = (np.arange(h) + 0.5) / h * (h - 1)
    x0 = np.minimum(np.floor(x).astype(np.int64), max(w - 2, 0))
    y0 = np.minimum(np.floor(y).astype(np.int64), max(h - 2, 0))
    ax = (x - x0)[None, :, None]
    ay = (y - y0)[:, None, None]
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    top = img[y0][:, x0] * (1 - ax) + img[y0][:, x1] * ax
    bottom = img[y1][:, x0] * (1 - ax) + img[y1][:, x1] * ax
    return (top * (1 - ay) + bottom * ay).astype(np.float32)


# --------------------------------------------------------------------------- reprojection

# What the reprojection reads: an Environment, or this for plain arrays (frame None: identity).
Source = namedtuple("Source", "kind pixels lattice frame", defaults=("gl", None))

BOX, BILINEAR = "box", "bilinear"
SUB_SAMPLES = 4              # sub-samples a texel side where nothing exact applies (at least)


def reading(source_texels, output_texels):
    """How a source is read for an area average: as boxes where it has at least as many
    texels as the output, else as its bilinear interpolant."""
    return BOX if source_texels >= output_texels else BILINEAR


def source_texels(kind, shape):
    return shape[0] * shape[1] if kind == "latlong" else 6 * shape[1] * shape[1]


def _frame(src):
    frame = getattr(src, "frame", None)
    return np.eye(3) if frame is None else np.asarray(frame, np.float64)


def lattice_edges(n, lattice):
    """The n + 1 face coordinates between a lattice's texels, in the 'gl' orientation (both
    lattices are symmetric: edge n - k = -edge k)."""
    lo, hi = texel_cells(n, lattice)
    return np.concatenate([lo, hi[-1:]])


def to_gl_orientation(faces, lattice):
    """OpenEXR's faces (6, n, n, C) flipped into the 'gl' table's orientation (left-right on
    +-X and +-Z, top-bottom on +-Y); 'gl' faces as they are. Its own inverse."""
    if lattice == "gl":
        return faces
    out = np.array(faces)
    for face in range(6):
        out[face] = faces[face][::-1] if face in (2, 3) else faces[face][:, ::-1]
    return out


SIGNED_PERMUTATIONS = [np.eye(3)[list(order)] * np.array(signs, float)[:, None]
                       for order in itertools.permutations(range(3))
                       for signs in itertools.product((1, -1), repeat=3)]


def signed_permutation(frame):
    """The frame as an exact signed permutation (a symmetry of every cube lattice), or None."""
    rounded = np.round(frame)
    exact = np.allclose(frame, rounded, atol=1e-12) and (np.abs(rounded).sum(0) == 1).all()
    return rounded if exact else None


def latlong_frame(frame):
    """(P, theta) with frame = P R(theta): P a signed permutation, R(theta) a turn about the
    file's +Y (frames.rotation_about_y), theta as near 0 as can be; None when the frame does
    not keep the file's y axis on a world axis."""
    best = None
    for p in SIGNED_PERMUTATIONS:
        r = p.T @ frame
        if not (abs(r[1, 1] - 1.0) < 1e-12 and abs(np.linalg.det(r) - 1.0) < 1e-9):
            continue
        theta = math.atan2(r[0, 2], r[0, 0])
        if best is None or abs(theta) < abs(best[1]) - 1e-15:
            best = (p, theta)
    return best


def relabel(faces, permutation):
    """Faces (6, n, n, C) of a cube on a symmetric lattice, 'gl' orientation, seen through
    world = permutation @ file: texel A of the result is texel permutation^T A of `faces`."""
    if np.array_equal(permutation, np.eye(3)):
        return faces
    n = faces.shape[1]
    face, j, i = (a.ravel() for a in np.meshgrid(np.arange(6), np.arange(n), np.arange(n),
                                                 indexing="ij"))
    f2, i2, j2 = overlap.map_texels(overlap.face_map(permutation.T), n, face, i, j)
    return faces.reshape(6 * n * n, -1)[(f2 * n + j2) * n + i2].reshape(faces.shape)


MAX_SOURCE_RATIO = 16        # a latlong with more texels than this times the output's is halved


def reduced_latlong(img, output_texels):
    """Exact 2 x 2 halvings (downsample_latlong) of a latlong while it has more than
    MAX_SOURCE_RATIO times the output's texels: it ends with 4 to 16 times as many, and
    the overlaps to compute stay about that many."""
    while (img.shape[0] % 2 == 0 and img.shape[1] % 2 == 0
           and img.shape[0] * img.shape[1] > MAX_SOURCE_RATIO * output_texels):
        img = downsample_latlong(img)
    return img


@lru_cache(maxsize=8)
def _latlong_weights(width, height, phase, n, lattice, mode):
    """The weights of a latlong (left column edge at phi = phase) in the texels of an n cube
    ('gl' orientation, `lattice`'s edges), for the orbits' representatives: (reps, maps,
    indptr, rows, cols, weight normalised per texel, raw solid angles)."""
    reps, maps = overlap.orbits(n, width, phase)
    edges = lattice_edges(n, lattice)
    face, i, j = reps[:, 0], reps[:, 1], reps[:, 2]
    build = overlap.box_weights if mode == BOX else overlap.bilinear_weights
    texel, rows, cols, weight = build(width, height, phase, face, edges[i], edges[i + 1],
                                      edges[j], edges[j + 1])
    indptr = overlap.csr(texel, len(reps))
    normalised = weight / np.bincount(texel, weight, minlength=len(reps))[texel]
    return reps, maps, indptr, rows, cols, normalised, weight


def _apply(mode, weights, n, width, height, cube, latlong, total, normalised=True):
    """apply_orbits; a GATHER on numba's threads (as many as --threads allows), each on
    representatives with about as many entries: their orbits are disjoint, so each texel is
    still summed by one thread in one order, whatever the thread count."""
    reps, maps, indptr, rows, cols, normal, raw = weights
    weight = normal if normalised else raw
    done = np.zeros(6 * n * n, np.bool_)
    threads = numba.get_num_threads() if mode == overlap.GATHER else 1
    cuts = np.searchsorted(indptr, np.linspace(0, indptr[-1], threads + 1)[1:-1])
    bounds = list(zip([0, *cuts], [*cuts, len(reps)]))

    def part(bound):
        a, b = bound
        overlap.apply_orbits(mode, reps[a:b], maps, indptr[a:b + 1], rows, cols, weight, n,
                             width, height, cube, latlong, total, done)
    if threads == 1:
        part(bounds[0])
    else:
        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(part, bounds))
    if not done.all():
        raise AssertionError("the symmetries missed a texel")     # an internal invariant


def _latlong_to_cube(img, frame, n, lattice, how=None):
    split = latlong_frame(frame)
    if split is None:
        return None
    permutation, theta = split
    img = reduced_latlong(img, 6 * n * n)
    h, w = img.shape[:2]
    weights = _latlong_weights(w, h, -math.pi - theta, n, lattice,
                               how or reading(h * w, 6 * n * n))
    cube = np.empty((6 * n * n, 3), np.float32)
    _apply(overlap.GATHER, weights, n, w, h, cube,
           np.ascontiguousarray(img.reshape(-1, 3), np.float32), np.zeros((1, 4)))
    return to_gl_orientation(relabel(cube.reshape(6, n, n, 3), permutation), lattice)


def _cube_box(faces, src_edges, n, dst_edges, cells=1 << 21):
    """Exact box overlap of a cube (6, m, m, 3, 'gl' orientation, face edges src_edges) onto
    the texels of another on the same faces: each merged cell of the two grids lies in one
    texel of each, its solid angle exact (face_rect_solid_angle's formula, vectorised)."""
    merged = np.union1d(src_edges, dst_edges)
    mid = 0.5 * (merged[:-1] + merged[1:])
    src_of = np.clip(np.searchsorted(src_edges, mid) - 1, 0, len(src_edges) - 2)
    dst_of = np.clip(np.searchsorted(dst_edges, mid) - 1, 0, n - 1)
    starts = np.flatnonzero(np.r_[True, np.diff(dst_of) > 0])

    def corner(x, y):
        return np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))
    out = np.empty((6, n, n, 3), np.float32)
    rows = max(1, int(cells * n / len(mid) ** 2))          # a band's merged cells about `cells`
    for b0 in range(0, n, rows):                       # destination rows, a band at a time
        band = slice(starts[b0], starts[b0 + rows] if b0 + rows < n else len(mid))
        t0, t1 = merged[:-1][band, None], merged[1:][band, None]
        s0, s1 = merged[None, :-1], merged[None, 1:]
        omega = corner(s1, t1) - corner(s0, t1) - corner(s1, t0) + corner(s0, t0)
        area = np.add.reduceat(np.add.reduceat(omega, starts, axis=1),
                               starts[b0:b0 + rows] - starts[b0], axis=0)
        for face in range(6):
            src = faces[face][src_of[band]][:, src_of].astype(np.float64) * omega[..., None]
            summed = np.add.reduceat(np.add.reduceat(src, starts, axis=1),
                                     starts[b0:b0 + rows] - starts[b0], axis=0)
            out[face, b0:b0 + rows] = summed / area[..., None]
    return out


def _cube_to_cube(faces, lattice_in, frame, n, lattice):
    permutation = signed_permutation(frame)
    if permutation is None:
        return None
    faces = relabel(to_gl_orientation(faces, lattice_in), permutation)
    m = faces.shape[1]
    if m == n and lattice_in == lattice:
        out = np.array(faces, np.float32)                  # on the output's lattice: itself
    elif reading(6 * m * m, 6 * n * n) == BOX:
        out = _cube_box(faces, lattice_edges(m, lattice_in), n, lattice_edges(n, lattice))
    else:
        return None
    return to_gl_orientation(np.ascontiguousarray(out, np.float32), lattice)


def to_cube(env, size, lattice="gl", how=None):
    """Reproject an environment (latlong or cube, any lattice and frame) to world-frame cube
    faces (6, size, size, 3) on `lattice`: each texel the area average of the source (see the
    module docstring); how = BOX or BILINEAR reads a latlong so whatever reading() says."""
    pixels, frame = env.pixels, _frame(env)
    if env.kind == "latlong":
        out = _latlong_to_cube(pixels, frame, size, lattice, how)
    else:
        out = _cube_to_cube(pixels, getattr(env, "lattice", "gl"), frame, size, lattice)
    if out is None:
        out = subsampled(env, "cube", size, lattice)
    return np.ascontiguousarray(out, np.float32)


def _cube_to_latlong(faces, lattice_in, frame, width):
    """A cube finer than the latlong, read as boxes: the latlong-cube overlaps of
    _latlong_weights scattered onto the latlong's texels."""
    permutation = signed_permutation(frame)
    height = width // 2
    n = faces.shape[1]
    if permutation is None or reading(6 * n * n, width * height) != BOX:
        return None
    faces = relabel(to_gl_orientation(faces, lattice_in), permutation)
    total = np.zeros((width * height, 4))
    _apply(overlap.SCATTER, _latlong_weights(width, height, -math.pi, n, lattice_in, BOX), n,
           width, height, np.ascontiguousarray(faces.reshape(-1, 3), np.float32),
           np.zeros((1, 3), np.float32), total, normalised=False)
    return (total[:, :3] / total[:, 3:]).astype(np.float32).reshape(height, width, 3)


def to_latlong(env, width, height=None, min_samples=SUB_SAMPLES):
    """Reproject an environment to a world-frame latlong `width` x `height` (default
    width/2), each texel the area average over its (u, v) footprint: exact overlaps where
    they apply (a finer cube, 2:1), else at least min_samples^2 sub-samples a texel."""
    height = width // 2 if height is None else height
    out = None
    if env.kind == "cube" and height == width // 2 and min_samples <= SUB_SAMPLES:
        out = _cube_to_latlong(env.pixels, getattr(env, "lattice", "gl"), _frame(env), width)
    if out is None:
        out = subsampled(env, "latlong", width, height=height, min_k=min_samples)
    return out


# --------------------------------------------------------------------------- sub-sampled

def _cube_subsamples(n, lattice, index, k):
    """Directions (K, k^2, 3) and weights d(omega)/d(area) of k x k sub-samples uniform over
    cube texels at flat indices `index` of an n cube on `lattice`."""
    face, rest = np.divmod(index, n * n)
    row, col = np.divmod(rest, n)
    lo, hi = texel_cells(n, lattice)
    off = (np.arange(k) + 0.5) / k
    a = lo[col][:, None, None] + (hi - lo)[col][:, None, None] * off[None, None, :]
    b = lo[row][:, None, None] + (hi - lo)[row][:, None, None] * off[None, :, None]
    a, b = np.broadcast_arrays(a, b)
    basis = (FACE_BASIS if lattice == "gl" else EXR_BASIS)[face]
    d = basis[:, None, None, 0] + a[..., None] * basis[:, None, None, 1] + b[..., None] * basis[:, None, None, 2]
    w = 1.0 / (1.0 + a * a + b * b) ** 1.5
    return d.reshape(len(index), k * k, 3) / np.sqrt(1.0 + a * a + b * b).reshape(len(index), -1, 1), \
        w.reshape(len(index), k * k)


def _latlong_subsamples(width, height, index, k):
    row, col = np.divmod(index, width)
    off = (np.arange(k) + 0.5) / k
    u = (col[:, None, None] + off[None, None, :]) / width
    v = (row[:, None, None] + off[None, :, None]) / height
    u, v = np.broadcast_arrays(u, v)
    phi, theta = (2.0 * u - 1.0) * math.pi, v * math.pi
    st = np.sin(theta)
    d = np.stack([st * np.sin(phi), np.cos(theta), -st * np.cos(phi)], -1)
    return d.reshape(len(index), k * k, 3), st.reshape(len(index), k * k)


def _padded(faces):
    """'gl' faces (6, n, n, 3) with a one-texel border from their neighbours (as _pad_into):
    (6, n + 2, n + 2, 3), texel (i, j) at [j + 1, i + 1]."""
    n = faces.shape[1]
    out = np.zeros((6, n + 2, n + 2, 3))
    out[:, 1:-1, 1:-1] = faces
    ring = [(j, i) for j in range(-1, n + 1) for i in (-1, n)] + \
           [(j, i) for j in (-1, n) for i in range(0, n)]
    j, i = np.array(ring).T
    for face in range(6):
        axis, s, t = FACE_BASIS[face]
        sc, tc = 2.0 * (i + 0.5) / n - 1.0, 2.0 * (j + 0.5) / n - 1.0
        d = axis + sc[:, None] * s + tc[:, None] * t
        f2, fx, fy = directions_to_texel(d, n, "gl")
        out[face, j + 1, i + 1] = _bilinear_in_face(faces, f2, fx, fy, clamp=True)
    return out


def _bilinear_in_face(faces, face, fx, fy, clamp):
    """Bilinear lookups at texel coordinates (fx, fy) of faces[face] (texel (i, j) at (i, j)),
    clamped to the face's edge texels."""
    h, w = faces.shape[1], faces.shape[2]
    fx = np.clip(fx, 0.0, w - 1.0)
    fy = np.clip(fy, 0.0, h - 1.0)
    x0 = np.minimum(fx.astype(np.int64), max(w - 2, 0))
    y0 = np.minimum(fy.astype(np.int64), max(h - 2, 0))
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    ax, ay = (fx - x0)[..., None], (fy - y0)[..., None]
    return ((faces[face, y0, x0] * (1 - ax) + faces[face, y0, x1] * ax) * (1 - ay)
            + (faces[face, y1, x0] * (1 - ax) + faces[face, y1, x1] * ax) * ay)


def read_source(kind, pixels, lattice, how, d):
    """The source's radiance at file directions d (..., 3), read as boxes (the texel each
    direction falls in) or bilinearly (a 'gl' cube through padded faces, so across edges)."""
    if kind == "latlong":
        h, w = pixels.shape[:2]
        u, v = directions_to_latlong(d)
        if how == BOX:
            return pixels[np.clip((v * h).astype(np.int64), 0, h - 1),
                          np.clip((u * w).astype(np.int64), 0, w - 1)]
        fx = u * w - 0.5
        fy = np.clip(v * h - 0.5, 0.0, h - 1.0)
        x0 = np.floor(fx)
        ax = (fx - x0)[..., None]
        x0 = x0.astype(np.int64) % w
        x1 = (x0 + 1) % w
        y0 = np.minimum(fy.astype(np.int64), max(h - 2, 0))
        y1 = np.minimum(y0 + 1, h - 1)
        ay = (fy - y0)[..., None]
        return ((pixels[y0, x0] * (1 - ax) + pixels[y0, x1] * ax) * (1 - ay)
                + (pixels[y1, x0] * (1 - ax) + pixels[y1, x1] * ax) * ay)
    n = pixels.shape[1]
    face, fx, fy = directions_to_texel(d, n, lattice)
    if how == BOX:
        return pixels[face, np.clip(np.floor(fy + 0.5).astype(np.int64), 0, n - 1),
                      np.clip(np.floor(fx + 0.5).astype(np.int64), 0, n - 1)]
    if lattice == "exr":
        return _bilinear_in_face(pixels, face, fx, fy, clamp=True)
    return _bilinear_in_face(_padded(pixels), face, fx + 1.0, fy + 1.0, clamp=True)


def subsampled(env, kind, size, lattice="gl", index=None, k=None, chunk=1 << 20, height=None,
               min_k=SUB_SAMPLES):
    """The area average (reading() by texel counts) of a cube (size, lattice) or latlong
    (width size, `height` rows, default size/2) output, by k x k sub-samples a texel (at least
    min_k, and 3 a source texel), each read at frame^T of its direction: the whole output
    (float32), or (K, 3) float64 at flat texel indices `index`."""
    frame = _frame(env)
    pixels = np.asarray(env.pixels, np.float32)
    src_lattice = getattr(env, "lattice", "gl")
    height = size // 2 if height is None else height
    count = 6 * size * size if kind == "cube" else size * height
    if env.kind == "latlong":
        pixels = reduced_latlong(pixels, count)
    how = reading(source_texels(env.kind, pixels.shape), count)
    if k is None:
        across = math.sqrt(source_texels(env.kind, pixels.shape) / count)
        k = max(min_k, int(math.ceil(3.0 * across)) if how == BOX else min_k)
    whole = index is None
    index = np.arange(count) if whole else np.asarray(index, np.int64)
    out = np.empty((len(index), 3))
    step = max(1, chunk // (k * k))
    for start in range(0, len(index), step):
        part = index[start:start + step]
        d, w = (_cube_subsamples(size, lattice, part, k) if kind == "cube"
                else _latlong_subsamples(size, height, part, k))
        values = read_source(env.kind, pixels, src_lattice, how, d @ frame)
        out[start:start + step] = (values * w[..., None]).sum(1) / w.sum(1)[:, None]
    if not whole:
        return out
    shape = (6, size, size, 3) if kind == "cube" else (height, size, 3)
    return out.astype(np.float32).reshape(shape)
