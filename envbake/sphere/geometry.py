"""Cube-map and latlong geometry exactly as SPEC.md states it.

World frame: right-handed, +Y up. Cube faces in the order +X, -X, +Y, -Y, +Z, -Z. Face texel
(col i, row j) of an n x n face has sc = 2(i + .5)/n - 1, tc = 2(j + .5)/n - 1 and looks along

    +X: ( 1, -tc, -sc)   -X: (-1, -tc,  sc)
    +Y: ( sc,  1,  tc)   -Y: ( sc, -1, -tc)
    +Z: ( sc, -tc,  1)   -Z: (-sc, -tc, -1)

which we write as  dir = axis + sc * s_axis + tc * t_axis  with the rows of FACE_BASIS.
Latlong (cmft's mapping): u = (1 + atan2(x, -z)/pi)/2, v = acos(y)/pi, row 0 at the top.

Two lattices of cube texels (`lattice`):

- 'gl': the table above at texel centres, sc = 2(i + .5)/n - 1: what OpenGL, Vulkan and
  Direct3D sample (DDS, KTX2).
- 'exr': OpenEXR's cube env map (ImfEnvmap.cpp, CubeMap::direction and pixelPosition), each
  face mirrored against the table: with u = 2i/(n-1) - 1, v = 2j/(n-1) - 1 (samples on the
  face edges, shared by neighbouring faces; u = v = 0 for n = 1), pixel (i, j) looks along

      +X: ( 1, -v,  u)   -X: (-1, -v, -u)
      +Y: ( u,  1, -v)   -Y: ( u, -1,  v)
      +Z: (-u, -v,  1)   -Z: ( u, -v, -1)

  i.e. the 'gl' faces flipped left-right for +-X and +-Z and top-bottom for +-Y. A pixel
  stands for the part of the face nearer to it than to its neighbours (a half texel at the
  edges, a quarter at the corners), whose solid angles sum to 4 pi.

Scalar @njit functions are the building blocks of every kernel; the vectorised numpy functions
below them serve orchestration and tests.
"""
import math

import numpy as np
from numba import njit

from ..config import NJIT

FACE_NAMES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")
FACE_SHORT = ("px", "nx", "py", "ny", "pz", "nz")
LATTICES = ("gl", "exr")
GL, EXR = 0, 1           # lattice codes inside kernels

# FACE_BASIS[face] = (axis, s_axis, t_axis); the direction of (sc, tc) is axis + sc*s + tc*t.
FACE_BASIS = np.array(
    [
        [[1, 0, 0], [0, 0, -1], [0, -1, 0]],
        [[-1, 0, 0], [0, 0, 1], [0, -1, 0]],
        [[0, 1, 0], [1, 0, 0], [0, 0, 1]],
        [[0, -1, 0], [1, 0, 0], [0, 0, -1]],
        [[0, 0, 1], [1, 0, 0], [0, -1, 0]],
        [[0, 0, -1], [-1, 0, 0], [0, -1, 0]],
    ],
    dtype=np.float64,
)


@njit(**NJIT)
def face_direction(face, sc, tc):
    """Unit direction of the point (sc, tc) in [-1, 1]^2 of a face (extrapolates outside).
    Written out case by case (the rows of FACE_BASIS) so kernels index no array."""
    if face == 0:
        x, y, z = 1.0, -tc, -sc
    elif face == 1:
        x, y, z = -1.0, -tc, sc
    elif face == 2:
        x, y, z = sc, 1.0, tc
    elif face == 3:
        x, y, z = sc, -1.0, -tc
    elif face == 4:
        x, y, z = sc, -tc, 1.0
    else:
        x, y, z = -sc, -tc, -1.0
    inv = 1.0 / math.sqrt(x * x + y * y + z * z)
    return x * inv, y * inv, z * inv


@njit(**NJIT)
def direction_to_face(x, y, z):
    """(face, sc, tc) of a direction: the face of its major axis (ties go to x, then y)."""
    ax, ay, az = abs(x), abs(y), abs(z)
    if ax >= ay and ax >= az:
        inv = 1.0 / ax
        if x >= 0.0:
            return 0, -z * inv, -y * inv
        return 1, z * inv, -y * inv
    if ay >= az:
        inv = 1.0 / ay
        if y >= 0.0:
            return 2, x * inv, z * inv
        return 3, x * inv, -z * inv
    inv = 1.0 / az
    if z >= 0.0:
        return 4, x * inv, -y * inv
    return 5, -x * inv, -y * inv


@njit(**NJIT)
def exr_face_direction(face, u, v):
    """Unit direction of OpenEXR's face position (u, v) in [-1, 1]^2 (see the docstring)."""
    if face == 0:
        x, y, z = 1.0, -v, u
    elif face == 1:
        x, y, z = -1.0, -v, -u
    elif face == 2:
        x, y, z = u, 1.0, -v
    elif face == 3:
        x, y, z = u, -1.0, v
    elif face == 4:
        x, y, z = -u, -v, 1.0
    else:
        x, y, z = u, -v, -1.0
    inv = 1.0 / math.sqrt(x * x + y * y + z * z)
    return x * inv, y * inv, z * inv


@njit(**NJIT)
def lattice_position(lattice, i, n):
    """Face coordinate of texel i of n: the centre 2(i + .5)/n - 1 ('gl') or OpenEXR's
    2i/(n-1) - 1 ('exr', 0 for n = 1)."""
    if lattice == GL:
        return 2.0 * (i + 0.5) / n - 1.0
    return 2.0 * i / (n - 1) - 1.0 if n > 1 else 0.0


@njit(**NJIT)
def texel_direction(lattice, face, i, j, n):
    """Unit direction of texel (column i, row j) of face `face` of an n x n cube."""
    a = lattice_position(lattice, i, n)
    b = lattice_position(lattice, j, n)
    if lattice == GL:
        return face_direction(face, a, b)
    return exr_face_direction(face, a, b)


@njit(**NJIT)
def apply_frame(frame, x, y, z):
    """frame @ (x, y, z): a file direction turned into the world's (Environment.frame)."""
    return (frame[0, 0] * x + frame[0, 1] * y + frame[0, 2] * z,
            frame[1, 0] * x + frame[1, 1] * y + frame[1, 2] * z,
            frame[2, 0] * x + frame[2, 1] * y + frame[2, 2] * z)


@njit(**NJIT)
def latlong_direction(u, v):
    """Unit direction of latlong coordinates u, v in [0, 1] (inverse of direction_to_latlong)."""
    phi = (2.0 * u - 1.0) * math.pi      # atan2(x, -z)
    theta = v * math.pi                  # acos(y)
    st = math.sin(theta)
    return st * math.sin(phi), math.cos(theta), -st * math.cos(phi)


@njit(**NJIT)
def direction_to_latlong(x, y, z):
    """Latlong (u, v) in [0, 1] of a unit direction."""
    u = 0.5 * (1.0 + math.atan2(x, -z) / math.pi)
    v = math.acos(min(1.0, max(-1.0, y))) / math.pi
    return u, v


@njit(**NJIT)
def face_rect_solid_angle(x0, y0, x1, y1):
    """Exact solid angle of the face rectangle [x0, x1] x [y0, y1] (face coordinates)."""
    return (_area_element_scalar(x0, y0) - _area_element_scalar(x0, y1)
            - _area_element_scalar(x1, y0) + _area_element_scalar(x1, y1))


@njit(**NJIT)
def _area_element_scalar(x, y):
    return math.atan2(x * y, math.sqrt(x * x + y * y + 1.0))


# ---------------------------------------------------------------------------------------------
# Vectorised versions for orchestration and tests.

def lattice_code(lattice):
    if lattice not in LATTICES:
        raise ValueError(f"unknown cube lattice {lattice!r}; use one of {LATTICES}")
    return LATTICES.index(lattice)


def texel_coords(n, lattice="gl"):
    """Face coordinates of n texels across a face: centres 2(i + .5)/n - 1 ('gl'), or
    OpenEXR's 2i/(n-1) - 1 ('exr')."""
    if lattice == "gl":
        return 2.0 * (np.arange(n) + 0.5) / n - 1.0
    return 2.0 * np.arange(n) / (n - 1) - 1.0 if n > 1 else np.zeros(1)


# EXR_BASIS[face] = (axis, u_axis, v_axis): OpenEXR's direction of (u, v) is axis + u*u_axis + v*v_axis
EXR_BASIS = np.array(
    [
        [[1, 0, 0], [0, 0, 1], [0, -1, 0]],
        [[-1, 0, 0], [0, 0, -1], [0, -1, 0]],
        [[0, 1, 0], [1, 0, 0], [0, 0, -1]],
        [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
        [[0, 0, 1], [-1, 0, 0], [0, -1, 0]],
        [[0, 0, -1], [1, 0, 0], [0, -1, 0]],
    ],
    dtype=np.float64,
)


def cube_directions(n, lattice="gl"):
    """Unit directions of every texel, shape (6, n, n, 3), indexed [face, row, col]."""
    c = texel_coords(n, lattice)
    sc = c[None, :, None]
    tc = c[:, None, None]
    basis = FACE_BASIS if lattice == "gl" else EXR_BASIS
    out = np.empty((6, n, n, 3))
    for face in range(6):
        axis, s, t = basis[face]
        d = axis + sc * s + tc * t
        out[face] = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return out


def texel_directions(index, n, lattice="gl"):
    """Unit directions (K, 3) of the texels at flat indices `index` of an n x n cube
    ((face * n + row) * n + col), without building the whole cube."""
    face, rest = np.divmod(np.asarray(index, np.int64), n * n)
    row, col = np.divmod(rest, n)
    c = texel_coords(n, lattice)
    b = (FACE_BASIS if lattice == "gl" else EXR_BASIS)[face]
    d = b[:, 0] + c[col][:, None] * b[:, 1] + c[row][:, None] * b[:, 2]
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def texel_cells(n, lattice="gl"):
    """(lo, hi): the interval of face coordinates each of n texels stands for."""
    if lattice == "gl":
        e = 2.0 * np.arange(n + 1) / n - 1.0
        return e[:-1], e[1:]
    if n == 1:
        return np.array([-1.0]), np.array([1.0])
    c = texel_coords(n, lattice)
    return np.maximum(-1.0, c - 1.0 / (n - 1)), np.minimum(1.0, c + 1.0 / (n - 1))


def latlong_directions(width, height):
    """Unit directions of every texel centre of a latlong image, shape (height, width, 3)."""
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    phi = (2.0 * u[None, :] - 1.0) * np.pi
    theta = v[:, None] * np.pi
    st = np.sin(theta)
    return np.stack(np.broadcast_arrays(st * np.sin(phi), np.cos(theta), -st * np.cos(phi)), -1)


def directions_to_latlong(d):
    """Vectorised direction_to_latlong for an (..., 3) array."""
    u = 0.5 * (1.0 + np.arctan2(d[..., 0], -d[..., 2]) / np.pi)
    v = np.arccos(np.clip(d[..., 1], -1.0, 1.0)) / np.pi
    return u, v


def directions_to_face(d):
    """Vectorised direction_to_face for an (..., 3) array: (face, sc, tc)."""
    a = np.abs(d)
    major_axis = np.where((a[..., 0] >= a[..., 1]) & (a[..., 0] >= a[..., 2]), 0,
                          np.where(a[..., 1] >= a[..., 2], 1, 2))
    major = np.take_along_axis(d, major_axis[..., None], -1)[..., 0]
    face = 2 * major_axis + (major < 0)
    b = FACE_BASIS[face]
    sc = np.einsum("...k,...k->...", d, b[..., 1, :]) / np.abs(major)
    tc = np.einsum("...k,...k->...", d, b[..., 2, :]) / np.abs(major)
    return face, sc, tc


def _area_element(x, y):
    # Solid angle subtended by the face rectangle [0, x] x [0, y] at distance 1:
    # atan(xy / sqrt(x^2 + y^2 + 1)) (e.g. Driscoll, "Cubemap texel solid angle").
    return np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))


def cube_solid_angles(n, lattice="gl"):
    """Exact solid angle of every texel of an n x n face, shape (n, n); the same for all faces
    (for 'exr', of the part of the face each pixel stands for)."""
    lo, hi = texel_cells(n, lattice)
    return (_area_element(hi[None, :], hi[:, None]) - _area_element(lo[None, :], hi[:, None])
            - _area_element(hi[None, :], lo[:, None]) + _area_element(lo[None, :], lo[:, None]))


def directions_to_texel(d, n, lattice="gl"):
    """(face, fx, fy) of directions (..., 3): continuous texel coordinates, texel (i, j) at
    (fx, fy) = (i, j); within [-0.5, n - 0.5] ('gl') or [0, n - 1] ('exr')."""
    face, sc, tc = directions_to_face(d)
    if lattice == "gl":
        return face, (sc + 1) * 0.5 * n - 0.5, (tc + 1) * 0.5 * n - 0.5
    pole = (face == 2) | (face == 3)
    u, v = np.where(pole, sc, -sc), np.where(pole, -tc, tc)
    return face, (u + 1) * 0.5 * (n - 1), (v + 1) * 0.5 * (n - 1)


def latlong_solid_angles(width, height):
    """Exact solid angle of each texel row of a latlong image, shape (height,)."""
    theta = np.arange(height + 1) * np.pi / height
    return (2.0 * np.pi / width) * (np.cos(theta[:-1]) - np.cos(theta[1:]))
