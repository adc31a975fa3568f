"""Textured quad lights: the polygon's form factor times a fetch from the light's prefiltered
chain (Heitz, Dupuy, Hill & Neubelt 2016, section 5.3; the chain: light_texture.py).

In the LTC's space (the quad's corners L_i = M^-1 (q_i - p) in the shading frame; for
Lambert, the normal's frame and M = I) the clamped cosine weighs the quad's plane with
light_texture.py's kernel K_h around the point nearest the eye, h that plane's distance.
So the shader fetches the chain there, at the level whose kernel width matches h in texels:

    +---------------------------------------------------------------------------------+
    |  n = (L2 - L0) x (L3 - L1),  area = |n| / 2,  d = |n . L0| / |n|                 |
    |  x = (n . L0) n / |n|^2                         (the plane's point nearest 0)    |
    |  (u, v) = the quad's bilinear coordinates of x  (u along 0 -> 1, v along 0 -> 3) |
    |  s = sqrt(W H) d / sqrt(area),   lod = s / 2 (s < 2),  log2 s (s >= 2)           |
    |  light = RGB / A of the chain at (u, v, lod), trilinear, clamp to edge           |
    |  specular = F(M^-1 quad) light (F0 t2.x + (F90 - F0) t2.y)                      |
    |  diffuse  = F(quad) light                           (the same, M = I)           |
    +---------------------------------------------------------------------------------+

(W x H: level 0's texels; level k's kernel spans 2^k of them, level 0 none, so below two
texels the lod blends level 0 with level 1 linearly in s.) Neither is exact: the fetch is
the kernel-weighted mean of the light over the quad for a plane facing the eye, which the
plane in the LTC's space only approaches (tests/test_light_texture.py measures it).
"""
import math

import numpy as np
from numba import njit

from ..config import NJIT
from ..errors import ShapeError
from .ellipse import _fresnel, _ltc, _normal_frame, _vector
from .polygon import clipped_form_factor


@njit(**NJIT)
def level_fetch(texels, offsets, sizes, level, u, v):
    """(r, g, b, a): the bilinear fetch of `level` at (u, v), clamp to edge, as a GPU does."""
    h, w = sizes[level, 0], sizes[level, 1]
    base = offsets[level]
    fx = min(max(u, 0.0), 1.0) * w - 0.5
    fy = min(max(v, 0.0), 1.0) * h - 0.5
    x0 = int(math.floor(fx))
    y0 = int(math.floor(fy))
    ax = fx - x0
    ay = fy - y0
    a00 = base + (min(max(y0, 0), h - 1) * w + min(max(x0, 0), w - 1)) * 4
    a01 = base + (min(max(y0, 0), h - 1) * w + min(max(x0 + 1, 0), w - 1)) * 4
    a10 = base + (min(max(y0 + 1, 0), h - 1) * w + min(max(x0, 0), w - 1)) * 4
    a11 = base + (min(max(y0 + 1, 0), h - 1) * w + min(max(x0 + 1, 0), w - 1)) * 4
    w00, w01, w10, w11 = (1.0 - ax) * (1.0 - ay), ax * (1.0 - ay), (1.0 - ax) * ay, ax * ay
    return (w00 * texels[a00] + w01 * texels[a01] + w10 * texels[a10] + w11 * texels[a11],
            w00 * texels[a00 + 1] + w01 * texels[a01 + 1] + w10 * texels[a10 + 1] + w11 * texels[a11 + 1],
            w00 * texels[a00 + 2] + w01 * texels[a01 + 2] + w10 * texels[a10 + 2] + w11 * texels[a11 + 2],
            w00 * texels[a00 + 3] + w01 * texels[a01 + 3] + w10 * texels[a10 + 3] + w11 * texels[a11 + 3])


@njit(**NJIT)
def chain_fetch(texels, offsets, sizes, u, v, lod):
    """(r, g, b) = RGB / A of the chain at (u, v), trilinear between the levels at `lod`."""
    last = sizes.shape[0] - 1
    lod = min(max(lod, 0.0), float(last))
    k = min(int(math.floor(lod)), last)
    t = lod - k
    r, g, b, a = level_fetch(texels, offsets, sizes, k, u, v)
    if t > 0.0 and k < last:
        r1, g1, b1, a1 = level_fetch(texels, offsets, sizes, k + 1, u, v)
        r, g, b, a = (r + t * (r1 - r), g + t * (g1 - g), b + t * (b1 - b), a + t * (a1 - a))
    a = max(a, 1e-30)
    return r / a, g / a, b / a


@njit(**NJIT)
def bilinear_coordinates(q, x0, x1, x2):
    """(u, v) with x = (1-u)(1-v) q0 + u(1-v) q1 + u v q2 + (1-u) v q3 for x in the plane of the
    planar quad q (4, 3): the quadratic of Quilez's inverse, the root nearest the quad."""
    ex, ey, ez = q[1, 0] - q[0, 0], q[1, 1] - q[0, 1], q[1, 2] - q[0, 2]
    fx, fy, fz = q[3, 0] - q[0, 0], q[3, 1] - q[0, 1], q[3, 2] - q[0, 2]
    nx, ny, nz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
    # 2D coordinates in the plane: along e, and along n x e
    le = math.sqrt(ex * ex + ey * ey + ez * ez)
    ax_, ay_, az_ = ex / le, ey / le, ez / le
    bx, by, bz = ny * az_ - nz * ay_, nz * ax_ - nx * az_, nx * ay_ - ny * ax_
    lb = math.sqrt(bx * bx + by * by + bz * bz)
    bx, by, bz = bx / lb, by / lb, bz / lb

    ox, oy, oz = q[0, 0], q[0, 1], q[0, 2]
    e0 = (q[1, 0] - ox) * ax_ + (q[1, 1] - oy) * ay_ + (q[1, 2] - oz) * az_
    e1 = (q[1, 0] - ox) * bx + (q[1, 1] - oy) * by + (q[1, 2] - oz) * bz
    f0 = (q[3, 0] - ox) * ax_ + (q[3, 1] - oy) * ay_ + (q[3, 2] - oz) * az_
    f1 = (q[3, 0] - ox) * bx + (q[3, 1] - oy) * by + (q[3, 2] - oz) * bz
    c0 = (q[2, 0] - ox) * ax_ + (q[2, 1] - oy) * ay_ + (q[2, 2] - oz) * az_
    c1 = (q[2, 0] - ox) * bx + (q[2, 1] - oy) * by + (q[2, 2] - oz) * bz
    h0 = (x0 - ox) * ax_ + (x1 - oy) * ay_ + (x2 - oz) * az_
    h1 = (x0 - ox) * bx + (x1 - oy) * by + (x2 - oz) * bz
    g0, g1 = c0 - e0 - f0, c1 - e1 - f1                     # a - b + c - d, with a = 0
    k2 = g0 * f1 - g1 * f0
    k1 = e0 * f1 - e1 * f0 + h0 * g1 - h1 * g0
    k0 = h0 * e1 - h1 * e0
    if abs(k2) <= 1e-12 * abs(k1):
        vs = (-k0 / k1, -k0 / k1)
    else:
        disc = math.sqrt(max(k1 * k1 - 4.0 * k0 * k2, 0.0))
        r = -0.5 * (k1 + (disc if k1 >= 0.0 else -disc))
        vs = (r / k2, k0 / r if r != 0.0 else r / k2)
    best_u, best_v, best = 0.0, 0.0, 1e300
    for v in vs:
        d0, d1 = e0 + g0 * v, e1 + g1 * v
        u = (h0 - f0 * v) / d0 if abs(d0) >= abs(d1) else (h1 - f1 * v) / d1
        off = max(abs(u - 0.5), abs(v - 0.5))
        if off < best:
            best_u, best_v, best = u, v, off
    return best_u, best_v


@njit(**NJIT)
def textured_terms(R, p, quad, texels, offsets, sizes):
    """(|F|, r, g, b) of the unit-brightness textured quad (world, in order) seen from p,
    mapped by R (the normal's frame, or ltc_basis): its clipped form factor and the fetch."""
    local = np.empty((4, 3))
    for i in range(4):
        dx, dy, dz = quad[i, 0] - p[0], quad[i, 1] - p[1], quad[i, 2] - p[2]
        for r in range(3):
            local[i, r] = R[r, 0] * dx + R[r, 1] * dy + R[r, 2] * dz
    ff = clipped_form_factor(local, 4)
    ax, ay, az = local[2, 0] - local[0, 0], local[2, 1] - local[0, 1], local[2, 2] - local[0, 2]
    bx, by, bz = local[3, 0] - local[1, 0], local[3, 1] - local[1, 1], local[3, 2] - local[1, 2]
    nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    nn = nx * nx + ny * ny + nz * nz
    if not nn > 0.0:
        return 0.0, 0.0, 0.0, 0.0
    dist = nx * local[0, 0] + ny * local[0, 1] + nz * local[0, 2]
    u, v = bilinear_coordinates(local, dist * nx / nn, dist * ny / nn, dist * nz / nn)
    texels_side = math.sqrt(float(sizes[0, 0]) * float(sizes[0, 1]))
    s = texels_side * abs(dist) / math.sqrt(nn) / math.sqrt(0.5 * math.sqrt(nn))
    lod = 0.5 * s if s < 2.0 else math.log2(s)
    r, g, b = chain_fetch(texels, offsets, sizes, u, v, lod)
    return ff, r, g, b


# --------------------------------------------------------------------------- the Python API

def pack_chain(chain):
    """(texels: every level's RGBA flattened, float64; offsets (L,); sizes (L, 2)) for the
    kernels, from a chain [(h_k, w_k, 4), ...] (light_texture.py's)."""
    levels = [np.asarray(level) for level in chain]
    if not levels or any(lv.ndim != 3 or lv.shape[2] != 4 for lv in levels):
        raise ShapeError("a light texture's chain is a list of (height, width, 4) levels "
                         "(envbake.light_texture)")
    sizes = np.array([lv.shape[:2] for lv in levels], np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes[:, 0] * sizes[:, 1] * 4)[:-1]]).astype(np.int64)
    texels = np.concatenate([lv.astype(np.float64).ravel() for lv in levels])
    return texels, offsets, sizes


def quad_vertices(vertices):
    """A textured quad's corners (4, 3), checked: finite, planar, convex, not self-intersecting,
    not degenerate; ShapeError (a ValueError) naming what is wrong otherwise."""
    q = np.asarray(vertices, np.float64)
    if q.shape != (4, 3) or not np.all(np.isfinite(q)):
        raise ShapeError(f"a textured quad has 4 finite corners (4 x 3 numbers), not an array of "
                         f"shape {q.shape}")
    centre = q.mean(axis=0)
    normal = np.zeros(3)
    for i in range(4):                                         # Newell's normal
        normal += np.cross(q[i] - centre, q[(i + 1) % 4] - centre)
    size = max(np.linalg.norm(q - centre, axis=1).max(), 1e-300)
    if not np.linalg.norm(normal) > 1e-12 * size * size:
        raise ShapeError(f"the quad {q.tolist()} has no area: it is degenerate or crosses itself "
                         "(give its corners in order around it)")
    normal /= np.linalg.norm(normal)
    if np.abs((q - centre) @ normal).max() > 1e-6 * size:
        raise ShapeError(f"the quad {q.tolist()} is not planar (a corner is "
                         f"{np.abs((q - centre) @ normal).max():.3g} off its plane)")
    turns = [np.cross(q[(i + 1) % 4] - q[i], q[(i + 2) % 4] - q[(i + 1) % 4]) @ normal for i in range(4)]
    if min(turns) <= 0:
        raise ShapeError(f"the quad {q.tolist()} is not convex or crosses itself: give its corners "
                         "in order around it (vertex 0 -> 1 is u, 0 -> 3 is v)")
    return q


def textured_irradiance(chain, normal, vertices, position=(0.0, 0.0, 0.0)):
    """Lambert's E/pi (RGB) of a quad whose radiance is its texture (`chain` of
    envbake.light_texture; texture (0, 0) at vertex 0, u along 0 -> 1, v along 0 -> 3): the
    quad's form factor times the chain's fetch (not exact; module docstring)."""
    q = quad_vertices(vertices)
    ff, r, g, b = textured_terms(_normal_frame(normal), _vector(position, "position"), q, *pack_chain(chain))
    return ff * np.array([r, g, b])


def ltc_textured_shade(tables, chain, normal, view, roughness, vertices, f0=1.0, f90=1.0,
                       position=(0.0, 0.0, 0.0)):
    """ltc_shade for a quad whose radiance is its texture (`chain` of envbake.light_texture;
    texture (0, 0) at vertex 0, u along 0 -> 1, v along 0 -> 3), RGB: the LTC form factor
    times the chain's fetch at the footprint M^-1 makes of the quad, times F0 t2.x + (F90 -
    F0) t2.y (f0 may be RGB)."""
    q = quad_vertices(vertices)
    R, magnitude, fresnel = _ltc(tables, normal, view, roughness)
    ff, r, g, b = textured_terms(R, _vector(position, "position"), q, *pack_chain(chain))
    return ff * np.array([r, g, b]) * _fresnel(f0, f90, magnitude, fresnel)

