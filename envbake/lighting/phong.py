"""Phong's lobe over a polygonal light, exactly: Arvo's irradiance-tensor moments (Arvo 1995,
"Applications of Irradiance Tensors to the Simulation of Non-Lambertian Phenomena", §4).

For a spherical polygon P with great-circle edges (the projection of a planar polygon),
axis a and integer n >= 0, the axial moment and the double-axis moment (the cosine of a
second axis b, the surface normal, included) are

    +-----------------------------------------------------------------------------+
    |  tau_n = integral_P (a.l)^n dl                                              |
    |        = [ (n - 1) tau_{n-2}  +  s sum_i (a.m_i) E_i(n - 1) ] / (n + 1)      |
    |                                                                             |
    |  D_n   = integral_P (a.l)^n (b.l) dl                                        |
    |        = [ n (a.b) tau_{n-1}  +  s sum_i (b.m_i) E_i(n) ] / (n + 2)          |
    +-----------------------------------------------------------------------------+

with tau_0 the solid angle, tau_{-1} = 0, m_i the unit normal of edge i's plane
(l_i x l_i+1, normalised), s = +1 for a counter-clockwise polygon seen from outside the
sphere (-1 otherwise), and E_i(k) = integral over the edge of (a.u)^k dtheta. Both follow
from Stokes' theorem on the sphere applied to the tangent fields (a - (a.u)u)(a.u)^(n-1) and
(b - (b.u)u)(a.u)^n, whose surface divergences are (n-1)(a.u)^(n-2) - (n+1)(a.u)^n and
n (a.b)(a.u)^(n-1) - (n+2)(a.u)^n (b.u). Along edge i, u(theta) = cos(theta) l_i +
sin(theta) t_i (t_i = m_i x l_i, theta in [0, Theta_i]) and x = a.u = A cos + B sin, so with
x^2 + x'^2 = A^2 + B^2 = C^2:

    +-----------------------------------------------------------------------------+
    |  E(0) = Theta,   E(1) = A sin(Theta) + B (1 - cos(Theta)),                  |
    |  E(k) = [ (k - 1) C^2 E(k - 2)  -  [x^(k-1) x']_0^Theta ] / k                |
    +-----------------------------------------------------------------------------+

Every recurrence here runs forward with factors below 1 in magnitude ((k-1)C^2/k, (n-1)/(n+1))
and bounded boundary terms, so errors do not grow with n: measured against adaptive cubature
to ~1e-9 relative from n = 0 to 10,000 (tests/test_phong.py). max(0, a.l)^n is the moment of
the polygon clipped to a's hemisphere (and to b's, for D_n): the clip of a planar polygon by
a plane through the eye is again a polygon with great-circle edges.

n = 0 with the normal is Lambert: D_0 = pi x the form factor (polygon.py).
"""
import math

import numpy as np
from numba import njit

from ..config import NJIT
from .polygon import _unit, _vertices, clip_to_hemisphere

MAX_EXPONENT = 10000


@njit(**NJIT)
def _unit_vertices(points, count):
    """Unit directions of the vertices, dropping any at the eye or repeating the previous."""
    out = np.empty((count, 3))
    k = 0
    for i in range(count):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        r = math.sqrt(x * x + y * y + z * z)
        if r <= 0.0:
            continue
        x, y, z = x / r, y / r, z / r
        if k > 0 and abs(x - out[k - 1, 0]) + abs(y - out[k - 1, 1]) + abs(z - out[k - 1, 2]) < 1e-15:
            continue
        out[k, 0], out[k, 1], out[k, 2] = x, y, z
        k += 1
    if k > 1 and abs(out[0, 0] - out[k - 1, 0]) + abs(out[0, 1] - out[k - 1, 1]) + abs(out[0, 2] - out[k - 1, 2]) < 1e-15:
        k -= 1
    return out, k


@njit(**NJIT)
def solid_angle(l, k):
    """Signed solid angle of the spherical polygon of unit vertices l[:k] (a fan of Van
    Oosterom & Strackee's triangles): positive when counter-clockwise seen from outside."""
    total = 0.0
    for i in range(1, k - 1):
        a, b, c = l[0], l[i], l[i + 1]
        triple = (a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2])
                  + a[2] * (b[0] * c[1] - b[1] * c[0]))
        denominator = 1.0 + (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) + \
            (b[0] * c[0] + b[1] * c[1] + b[2] * c[2]) + (c[0] * a[0] + c[1] * a[1] + c[2] * a[2])
        total += 2.0 * math.atan2(triple, denominator)
    return total


@njit(**NJIT)
def _edge_moments(l, k, ax, ay, az, n, E, m):
    """For each edge i of the unit polygon l[:k]: m[i] its plane's unit normal, and E[i, j]
    = integral over the edge of (a.u)^j dtheta for j = 0..n (the recurrence above)."""
    for i in range(k):
        p, q = l[i], l[(i + 1) % k]
        cx = p[1] * q[2] - p[2] * q[1]
        cy = p[2] * q[0] - p[0] * q[2]
        cz = p[0] * q[1] - p[1] * q[0]
        s = math.sqrt(cx * cx + cy * cy + cz * cz)
        cos_t = min(1.0, max(-1.0, p[0] * q[0] + p[1] * q[1] + p[2] * q[2]))
        theta = math.atan2(s, cos_t)
        if s <= 1e-300:
            m[i, 0] = m[i, 1] = m[i, 2] = 0.0
            for j in range(n + 1):
                E[i, j] = 0.0
            continue
        mx, my, mz = cx / s, cy / s, cz / s
        m[i, 0], m[i, 1], m[i, 2] = mx, my, mz
        tx = my * p[2] - mz * p[1]                    # t = m x l_i, the edge's tangent at l_i
        ty = mz * p[0] - mx * p[2]
        tz = mx * p[1] - my * p[0]
        A = ax * p[0] + ay * p[1] + az * p[2]
        B = ax * tx + ay * ty + az * tz
        C2 = A * A + B * B
        sin_t = math.sin(theta)
        cos_t = math.cos(theta)
        x1 = A * cos_t + B * sin_t                    # x and x' at the edge's end
        d1 = -A * sin_t + B * cos_t
        x0, d0 = A, B                                 # ... and at its start
        E[i, 0] = theta
        if n >= 1:
            E[i, 1] = A * sin_t + B * (1.0 - cos_t)
        p1 = 1.0                                      # x^(j-1) at the end and the start
        p0 = 1.0
        for j in range(2, n + 1):
            p1 *= x1
            p0 *= x0
            E[i, j] = ((j - 1) * C2 * E[i, j - 2] - (p1 * d1 - p0 * d0)) / j


@njit(**NJIT)
def axial_moments(l, k, ax, ay, az, n):
    """tau_0 .. tau_n of the unit polygon l[:k] about axis a (no clipping here)."""
    E = np.empty((max(k, 1), n + 1))
    m = np.empty((max(k, 1), 3))
    tau = np.zeros(n + 1)
    if k < 3:
        return tau, E, m, 1.0
    _edge_moments(l, k, ax, ay, az, n, E, m)
    omega = solid_angle(l, k)
    s = 1.0 if omega >= 0.0 else -1.0
    tau[0] = abs(omega)
    for j in range(1, n + 1):
        edge = 0.0
        for i in range(k):
            edge += (ax * m[i, 0] + ay * m[i, 1] + az * m[i, 2]) * E[i, j - 1]
        previous = tau[j - 2] if j >= 2 else 0.0
        tau[j] = ((j - 1) * previous + s * edge) / (j + 1)
    return tau, E, m, s


@njit(**NJIT)
def phong_moment(points, count, ax, ay, az, n, normal, bx, by, bz):
    """integral over the polygon (points relative to the eye) of max(0, a.l)^n, times
    max(0, b.l) when `normal` is true."""
    q, c = points, count
    if n > 0:                                          # (a.l)^0 = 1 on the whole sphere
        q, c = clip_to_hemisphere(q, c, ax, ay, az)
    if normal:
        q, c = clip_to_hemisphere(q, c, bx, by, bz)
    l, k = _unit_vertices(q, c)
    if k < 3:
        return 0.0
    tau, E, m, s = axial_moments(l, k, ax, ay, az, n)
    if not normal:
        return max(0.0, tau[n])
    edge = 0.0
    for i in range(k):
        edge += (bx * m[i, 0] + by * m[i, 1] + bz * m[i, 2]) * E[i, n]
    previous = tau[n - 1] if n >= 1 else 0.0
    ab = ax * bx + ay * by + az * bz
    return max(0.0, (n * ab * previous + s * edge) / (n + 2))


# --------------------------------------------------------------------------- the Python API

def _exponent(exponent):
    if int(exponent) != exponent or not 0 <= exponent <= MAX_EXPONENT:
        raise ValueError(f"a Phong exponent is a whole number from 0 to {MAX_EXPONENT}, not {exponent}")
    return int(exponent)


def phong_polygon(vertices, axis, exponent, normal=None, position=(0.0, 0.0, 0.0)):
    """The exact integral over a polygon's spherical projection, seen from `position`, of
    max(0, axis.l)^exponent, times max(0, normal.l) when `normal` is given (Arvo's
    double-axis moment); the polygon clipped to the hemispheres involved. vertices (K, 3) in
    order (either winding); integer exponents 0 .. 10,000. With exponent 0 and a normal it
    is pi x Lambert's form factor (polygon_irradiance)."""
    points = _vertices(vertices) - np.asarray(position, np.float64)
    a = _unit(axis)
    b = _unit(normal) if normal is not None else np.zeros(3)
    return float(phong_moment(np.ascontiguousarray(points), len(points), a[0], a[1], a[2],
                              _exponent(exponent), normal is not None, b[0], b[1], b[2]))


def phong_shade(normal, view, exponent, vertices, position=(0.0, 0.0, 0.0)):
    """What a Phong-prefiltered map returns for a polygonal light of unit radiance: the
    normalised lobe ((n + 1)/2 pi) (r.l)+^n of the reflected direction r = 2 (n.v) n - v,
    integrated over the polygon; the prefilter's kernel for `--lobe phong` (SPEC.md)."""
    n, v = _unit(normal), _unit(view)
    r = 2.0 * float(n @ v) * n - v
    exponent = _exponent(exponent)
    return (exponent + 1) / (2.0 * math.pi) * phong_polygon(vertices, r, exponent, position=position)
