"""Sampling and reprojection of environments: latlong <-> cube, with area filtering.

Cube maps on the 'gl' lattice are sampled through *padded* faces: each face carries a one-texel border filled from
its neighbours, so a bilinear lookup never has to leave its face and there are no seams at cube
edges. A stack of padded cube levels (a pyramid) is stored flat, with per-level offsets and face
sizes, so the same sampler serves one cube and a whole mip chain.

OpenEXR's faces ('exr' lattice) hold their edges, so a bilinear lookup stays inside a face
without padding.

Shrinking area-filters: every output texel averages k x k sub-samples over the part of the
sphere it stands for, weighted by their solid angle, with k chosen so the sub-samples are no
farther apart than the source texels; each sub-sample is bilinear, so a one-texel sun keeps
its energy instead of aliasing. Every lookup goes through the environment's frame (world
direction w reads the file at frame^T w), so rotating or mirroring costs no resampling.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from ..config import NJIT, NJIT_PARALLEL
from .geometry import (EXR, GL, cell_direction, direction_to_face, direction_to_latlong,
                       direction_to_texel, face_direction, face_rect_solid_angle,
                       latlong_direction, lattice_code, texel_cell, texel_direction)


# --------------------------------------------------------------------------- samplers

@njit(**NJIT)
def sample_latlong(img, x, y, z):
    """Bilinear lookup of a latlong (H, W, 3) image: wraps in u, clamps at the poles."""
    u, v = direction_to_latlong(x, y, z)
    return _latlong_level(img, 0, img.shape[1], u, v)


@njit(**NJIT)
def _latlong_level(strip, start, w, u, v):
    """Bilinear lookup at latlong (u, v) of the w columns of `strip` (H, ..., 3) from column
    `start` (a level of a phi pyramid, or a whole latlong): wraps in u, clamps at the poles."""
    h = strip.shape[0]
    fx = u * w - 0.5 + w                  # >= 0, so int() is floor
    fy = min(max(v * h - 0.5, 0.0), h - 1.0)
    ix = int(fx)
    ax = fx - ix
    x0 = ix - w                           # in [-1, w - 1]
    if x0 < 0:
        x0 += w
    x1 = x0 + 1 if x0 + 1 < w else 0
    x0 += start
    x1 += start
    y0 = min(int(fy), h - 2) if h > 1 else 0
    ay = fy - y0 if h > 1 else 0.0
    y1 = min(y0 + 1, h - 1)
    p00 = strip[y0, x0]
    p10 = strip[y0, x1]
    p01 = strip[y1, x0]
    p11 = strip[y1, x1]
    w00 = (1.0 - ax) * (1.0 - ay)
    w10 = ax * (1.0 - ay)
    w01 = (1.0 - ax) * ay
    w11 = ax * ay
    return (p00[0] * w00 + p10[0] * w10 + p01[0] * w01 + p11[0] * w11,
            p00[1] * w00 + p10[1] * w10 + p01[1] * w01 + p11[1] * w11,
            p00[2] * w00 + p10[2] * w10 + p01[2] * w01 + p11[2] * w11)


@njit(**NJIT)
def sample_latlong_footprint(strip, starts, widths, spacing, x, y, z):
    """A latlong lookup for a sample that stands for `spacing` radians of the sphere: towards
    the poles a latlong row's texels narrow as sin(theta), so the sample reads the level of
    the phi pyramid whose texels are about `spacing` wide (trilinear between two levels),
    where a plain bilinear lookup would skip texels. Near the equator it is bilinear."""
    u, v = direction_to_latlong(x, y, z)
    column = 2.0 * math.pi / widths[0]                 # a texel's width at the equator
    if spacing * spacing <= column * column * (1.0 - y * y):
        return _latlong_level(strip, starts[0], widths[0], u, v)
    texel = column * max(math.sqrt(max(0.0, 1.0 - y * y)), 1e-9)
    top = widths.shape[0] - 1
    lod = min(max(math.log2(max(spacing / texel, 1.0)), 0.0), float(top))
    m0 = int(lod)
    t = lod - m0
    r, g, b = _latlong_level(strip, starts[m0], widths[m0], u, v)
    if t > 0.0 and m0 < top:
        r1, g1, b1 = _latlong_level(strip, starts[m0 + 1], widths[m0 + 1], u, v)
        r += (r1 - r) * t
        g += (g1 - g) * t
        b += (b1 - b) * t
    return r, g, b


def phi_pyramid(img):
    """A latlong (H, W, 3) and its halvings in width only (each texel the mean of two
    neighbours in its row, which have the same solid angle: energy is kept), down to an odd
    width or 4 texels, side by side in one (H, < 2W, 3) strip: (strip, first column of each
    level, widths) for sample_latlong_footprint."""
    levels = [np.ascontiguousarray(img, np.float32)]
    while levels[-1].shape[1] % 2 == 0 and levels[-1].shape[1] > 4:
        a = levels[-1]
        levels.append(0.5 * (a[:, 0::2] + a[:, 1::2]))
    widths = np.array([lv.shape[1] for lv in levels], np.int64)
    starts = np.concatenate([[0], np.cumsum(widths)[:-1]]).astype(np.int64)
    return np.ascontiguousarray(np.concatenate(levels, axis=1), np.float32), starts, widths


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
def sample_exr_cube(faces, x, y, z):
    """Bilinear lookup of OpenEXR cube faces (6, n, n, 3) at direction (x, y, z)."""
    n = faces.shape[1]
    face, fx, fy = direction_to_texel(EXR, x, y, z, n)
    f = faces[face]
    return bilinear_clamped(f, fx, fy, 0), bilinear_clamped(f, fx, fy, 1), bilinear_clamped(f, fx, fy, 2)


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


@njit(**NJIT_PARALLEL)
def _pad_into(faces, out, offset):
    """Write faces (6, n, n, 3) with a one-texel border taken from the neighbouring faces."""
    n = faces.shape[1]
    p = n + 2
    for fy in prange(6 * p):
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


@njit(**NJIT_PARALLEL)
def downsample_cube(faces):
    """Halve a cube (6, n, n, 3), each output texel the exact-solid-angle-weighted mean of its
    2x2 texels: energy is kept exactly."""
    n = faces.shape[1]
    m = n // 2
    out = np.empty((6, m, m, 3), np.float32)
    for fj in prange(6 * m):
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
    return out


@njit(**NJIT_PARALLEL)
def downsample_latlong(img):
    """Halve a latlong (H, W, 3): each output texel the solid-angle-weighted mean of its 2x2."""
    h, w = img.shape[0] // 2, img.shape[1] // 2
    H = img.shape[0]
    out = np.empty((h, w, 3), np.float32)
    for j in prange(h):
        # row solid angles are proportional to cos(theta0) - cos(theta1)
        wa = math.cos(math.pi * (2 * j) / H) - math.cos(math.pi * (2 * j + 1) / H)
        wb = math.cos(math.pi * (2 * j + 1) / H) - math.cos(math.pi * (2 * j + 2) / H)
        for i in range(w):
            for c in range(3):
                out[j, i, c] = (wa * (img[2 * j, 2 * i, c] + img[2 * j, 2 * i + 1, c])
                                + wb * (img[2 * j + 1, 2 * i, c] + img[2 * j + 1, 2 * i + 1, c])
                                ) / (2.0 * (wa + wb))
    return out


# --------------------------------------------------------------------------- reprojection

LATLONG, CUBE_GL, CUBE_EXR = 0, 1, 2        # source / destination modes of the kernel

# What the reprojection reads: an Environment, or this for plain arrays (frame None: identity).
Source = namedtuple("Source", "kind pixels lattice frame", defaults=("gl", None))


def _frame(src):
    frame = getattr(src, "frame", None)
    return np.eye(3) if frame is None else np.ascontiguousarray(frame, np.float64)


@njit(**NJIT)
def sample_source(mode, latlong, pyr, offsets, sizes, faces, frame, spacing, x, y, z):
    """The source's radiance towards world direction (x, y, z), read at frame^T (x, y, z) by
    a sample standing for `spacing` radians. `latlong` is a phi pyramid (strip, starts,
    widths)."""
    sx = frame[0, 0] * x + frame[1, 0] * y + frame[2, 0] * z
    sy = frame[0, 1] * x + frame[1, 1] * y + frame[2, 1] * z
    sz = frame[0, 2] * x + frame[1, 2] * y + frame[2, 2] * z
    if mode == LATLONG:
        return sample_latlong_footprint(latlong[0], latlong[1], latlong[2], spacing, sx, sy, sz)
    if mode == CUBE_GL:
        return sample_cube(pyr, offsets, sizes, 0, sx, sy, sz)
    return sample_exr_cube(faces, sx, sy, sz)


@njit(**NJIT_PARALLEL)
def _resample(src_mode, src_latlong, pyr, offsets, sizes, src_faces, frame, dst_mode, width,
              height, k, face0, face1):
    """Faces face0 .. face1 - 1 of the output (one call a face, so that an interrupt or a
    progress bar gets a turn between them); a latlong output is face 0."""
    nfaces = face1 - face0
    lattice = GL if dst_mode == CUBE_GL else EXR
    out = np.empty((nfaces, height, width, 3), np.float32)
    for fj in prange(nfaces * height):
        face = face0 + fj // height
        j = fj % height
        if dst_mode != LATLONG:
            b0, b1 = texel_cell(lattice, j, height)
        for i in range(width):
            acc0 = 0.0
            acc1 = 0.0
            acc2 = 0.0
            wsum = 0.0
            ka = k
            kb = k
            if dst_mode != LATLONG:
                a0, a1 = texel_cell(lattice, i, width)
                ac = 0.5 * (a0 + a1)
                bc = 0.5 * (b0 + b1)
                qc = 1.0 + ac * ac + bc * bc
                texel_omega = (a1 - a0) * (b1 - b0) / (qc * math.sqrt(qc))
            if src_mode == LATLONG and k > 1:
                # latlong texels narrow by sin(theta) towards the poles: twice as many
                # sub-samples a side within 17 degrees of them (nearer, where that is not
                # enough, the phi pyramid filters each lookup)
                if dst_mode != LATLONG:
                    x, y, z = texel_direction(lattice, face, i, j, width)
                else:
                    x, y, z = latlong_direction((i + 0.5) / width, (j + 0.5) / height)
                wy = frame[1, 0] * x + frame[1, 1] * y + frame[1, 2] * z      # the file's y
                sin_theta = math.sqrt(max(0.0, 1.0 - wy * wy))
                ka = 2 * k if sin_theta < 0.3 else k
                kb = ka if dst_mode != LATLONG else k
            # the angle a sub-sample stands for (which level of the phi pyramid it reads)
            spacing = (math.sqrt(texel_omega / (ka * kb)) if dst_mode != LATLONG
                       else math.pi / height / kb)
            for b in range(kb):
                for a in range(ka):
                    if dst_mode != LATLONG:
                        sc = a0 + (a1 - a0) * (a + 0.5) / ka
                        tc = b0 + (b1 - b0) * (b + 0.5) / kb
                        x, y, z = cell_direction(lattice, face, sc, tc)
                        q = 1.0 + sc * sc + tc * tc
                        w = 1.0 / (q * math.sqrt(q))       # d(omega)/d(area) on the face
                    else:
                        u = (i + (a + 0.5) / ka) / width
                        v = (j + (b + 0.5) / kb) / height
                        x, y, z = latlong_direction(u, v)
                        w = math.sin(v * math.pi)
                    r, g, bl = sample_source(src_mode, src_latlong, pyr, offsets, sizes,
                                             src_faces, frame, spacing, x, y, z)
                    acc0 += w * r
                    acc1 += w * g
                    acc2 += w * bl
                    wsum += w
            out[face - face0, j, i, 0] = acc0 / wsum
            out[face - face0, j, i, 1] = acc1 / wsum
            out[face - face0, j, i, 2] = acc2 / wsum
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


_EMPTY_LATLONG = phi_pyramid(np.zeros((1, 2, 3), np.float32))
_EMPTY_FACES = np.zeros((6, 1, 1, 3), np.float32)
_EMPTY_PYR = (np.zeros(1, np.float32), np.zeros(1, np.int64), np.zeros(1, np.int64))


# Sub-samples per output texel side, per source texel: bilinear sub-samples on a grid that is
# not aligned with the source grid keep a one-texel sun's energy to ~0.2% at 3 per texel
# (1 per texel: errors of several percent). Before gathering, exact 2x2 reductions bring the
# source down to at most MAX_RATIO texels per output texel, which bounds the cost.
OVERSAMPLING = 3.0
MAX_RATIO = 2.0


def _supersampling(src_texel_angle, dst_texel_angle):
    ratio = dst_texel_angle / src_texel_angle
    return 1 if ratio <= 0.5 else max(1, int(math.ceil(OVERSAMPLING * ratio - 1e-9)))


def _texel_angle(kind, lattice, n):
    """About the angle across a texel: a latlong's 2 pi / width; the central texel of a cube
    face, 2/n radians (2/(n-1) on OpenEXR's lattice)."""
    if kind == "latlong":
        return 2 * math.pi / n
    return 2.0 / max(1, n - 1) if lattice == "exr" else 2.0 / n


def _reduced(env, dst_texel_angle):
    """`env` with exact 2x2 reductions of its pixels while it has more than MAX_RATIO texels
    per output texel side (an OpenEXR cube first becomes a 'gl' cube of about its size)."""
    pixels, lattice = env.pixels, getattr(env, "lattice", "gl")
    if env.kind == "cube" and lattice == "exr":
        n = pixels.shape[1]
        if dst_texel_angle / _texel_angle("cube", "exr", n) <= MAX_RATIO:
            return env
        m = 1 << (n.bit_length() - 1)
        pixels = to_cube(Source("cube", pixels, "exr"), m)
        lattice = "gl"
    while True:
        if env.kind == "cube":
            n = pixels.shape[1]
            if n % 2 or dst_texel_angle / _texel_angle("cube", "gl", n) <= MAX_RATIO:
                break
            pixels = downsample_cube(np.ascontiguousarray(pixels, np.float32))
        else:
            h, w = pixels.shape[:2]
            if h % 2 or w % 2 or dst_texel_angle / (2 * math.pi / w) <= MAX_RATIO:
                break
            pixels = downsample_latlong(np.ascontiguousarray(pixels, np.float32))
    if pixels is env.pixels:
        return env
    return Source(env.kind, pixels, lattice, getattr(env, "frame", None))


def _source_args(env):
    """(mode, latlong, pyramid..., faces, frame, texel angle) of an environment for _resample."""
    frame = _frame(env)
    if env.kind == "latlong":
        img = np.ascontiguousarray(env.pixels, np.float32)
        return (LATLONG, phi_pyramid(img), *_EMPTY_PYR, _EMPTY_FACES, frame,
                _texel_angle("latlong", "", img.shape[1]))
    n = env.pixels.shape[1]
    if getattr(env, "lattice", "gl") == "exr":
        return (CUBE_EXR, _EMPTY_LATLONG, *_EMPTY_PYR, np.ascontiguousarray(env.pixels, np.float32),
                frame, _texel_angle("cube", "exr", n))
    pyr, offsets, sizes = pad_pyramid([env.pixels])
    return CUBE_GL, _EMPTY_LATLONG, pyr, offsets, sizes, _EMPTY_FACES, frame, _texel_angle("cube", "gl", n)


def to_cube(env, size, lattice="gl", min_samples=1):
    """Reproject an environment (latlong or cube, any lattice and frame) to world-frame cube
    faces (6, size, size, 3) on `lattice`. min_samples: sub-samples per texel side at least, so that
    each texel averages the bilinear source over its area even where the output is finer
    than the source (3: within ~0.05% of the exact average on photographed HDRIs)."""
    dst_angle = _texel_angle("cube", lattice, size)
    *args, src_angle = _source_args(_reduced(env, dst_angle))
    k = max(min_samples, _supersampling(src_angle, dst_angle))
    dst = CUBE_GL if lattice_code(lattice) == GL else CUBE_EXR
    return np.concatenate([_resample(*args, dst, size, size, k, face, face + 1) for face in range(6)])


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


def to_latlong(env, width, height=None, min_samples=1):
    """Reproject an environment to a world-frame latlong `width` x `height` (default width/2),
    each texel the area average of its (u, v) footprint; min_samples as to_cube's."""
    dst_angle = 2 * math.pi / width
    *args, src_angle = _source_args(_reduced(env, dst_angle))
    k = max(min_samples, _supersampling(src_angle, dst_angle))
    return _resample(*args, LATLONG, width, height or width // 2, k, 0, 1)[0]
