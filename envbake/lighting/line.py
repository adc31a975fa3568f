"""Line and tube lights: the clamped cosine integrated along a segment, for Lambert's diffuse
and the LTC specular (Heitz & Hill 2017, "Real-Time Line- and Disk-Light Shading with
Linearly Transformed Cosines", section 2).

A tube (the side of a cylinder of radius R around p0 -> p1; its ends closed and dark) is
seen from a point at distance D > R from its axis between the two tangent lines: the
rectangle it shows the point, of half-width R' = R sqrt(D^2 - R^2)/D, whose long axis is the
axis moved towards the point by R^2/D, facing it. A ribbon that thin integrates the cosine
along its middle line times its width; for the segment a -> b (unit direction w, closest
point p_o to the origin, d = |p_o|, l = (x . w) along it) and a width W across it:

    +---------------------------------------------------------------------------------+
    |  I = W / (2 pi) [ p_o.z F_po(l) + w.z F_w(l) ]  from l_a to l_b                 |
    |  F_po(l) = l / (d (d^2 + l^2)) + atan(l/d) / d^2,   F_w(l) = l^2 / (d (d^2 + l^2)) |
    +---------------------------------------------------------------------------------+

(Heitz & Hill's eq. 9-11; exact for an infinitely thin ribbon, first order in W/d for a
wide one), after clipping the segment to z >= 0. M^-1 maps the ribbon to a ribbon whose
width across the plane of the eye and its middle line is W / |M^T o| (o that plane's unit
normal; normals go by the inverse transpose). M^-1 also widens it next to its distance by
up to 1/alpha, so a tube that is thin as seen is not always thin in the LTC's space: where
the mapped rectangle's width (its whole extent, M^-1 2 R' o) exceeds THIN times the mapped
line's distance, or the line crosses the horizon, the rectangle itself is integrated
(polygon.py's edge sum), exactly. So:

    +---------------------------------------------------------------------------------+
    |  W' = 2 R' / |M^T o|,  d' = the distance of M^-1 middle line (M = I: Lambert)   |
    |  F = I(M^-1 middle line, W')   if |M^-1 2 R' o| < THIN d', the line above z = 0 |
    |    = F(M^-1 rectangle)             otherwise                                   |
    |  specular = F (F0 t2.x + (F90 - F0) t2.y),   diffuse = F with M = I             |
    +---------------------------------------------------------------------------------+

Neither is exact for a cylinder (no closed form of a cylinder's projection is used): both
integrate the rectangle the tube shows the point (the line integral to first order in its
width). A point within R of the axis sees no side (the ends hide it, or it is inside): 0.
"""
import math

import numpy as np
from numba import njit

from ..config import NJIT
from ..errors import ShapeError
from .ellipse import _apply, _fresnel, _ltc, _normal_frame, _vector, positive_radius
from .polygon import clipped_form_factor

THIN = 0.02       # a ribbon narrower than this times its distance is integrated along its line


@njit(**NJIT)
def line_form_factor(ax, ay, az, bx, by, bz, width):
    """The boxed I for the segment a -> b and the width W (a frame whose z is the normal)."""
    if az <= 0.0 and bz <= 0.0:
        return 0.0
    if az < 0.0:
        t = az / (az - bz)
        ax, ay, az = ax + t * (bx - ax), ay + t * (by - ay), 0.0
    elif bz < 0.0:
        t = bz / (bz - az)
        bx, by, bz = bx + t * (ax - bx), by + t * (ay - by), 0.0
    wx, wy, wz = bx - ax, by - ay, bz - az
    length = math.sqrt(wx * wx + wy * wy + wz * wz)
    if not length > 0.0:
        return 0.0
    wx, wy, wz = wx / length, wy / length, wz / length
    la = ax * wx + ay * wy + az * wz
    lb = la + length
    px, py, pz = ax - la * wx, ay - la * wy, az - la * wz
    d = math.sqrt(px * px + py * py + pz * pz)
    if not d > 0.0:
        return 0.0
    d2 = d * d
    f_a = pz * (la / (d * (d2 + la * la)) + math.atan(la / d) / d2) + wz * la * la / (d * (d2 + la * la))
    f_b = pz * (lb / (d * (d2 + lb * lb)) + math.atan(lb / d) / d2) + wz * lb * lb / (d * (d2 + lb * lb))
    return max(0.0, width * (f_b - f_a) / (2.0 * math.pi))


@njit(**NJIT)
def tube_in(R, p, p0, p1, radius, ltc):
    """I of the tube (world p0 -> p1, radius) seen from p, mapped by R: the normal's frame
    (ltc False: the width as it is) or ltc_basis (ltc True: the width divided by |M^T o|)."""
    ax, ay, az = p0[0] - p[0], p0[1] - p[1], p0[2] - p[2]
    bx, by, bz = p1[0] - p[0], p1[1] - p[1], p1[2] - p[2]
    wx, wy, wz = bx - ax, by - ay, bz - az
    inv = 1.0 / math.sqrt(wx * wx + wy * wy + wz * wz)
    wx, wy, wz = wx * inv, wy * inv, wz * inv
    s = ax * wx + ay * wy + az * wz
    fx, fy, fz = ax - s * wx, ay - s * wy, az - s * wz            # the axis' closest point
    D2 = fx * fx + fy * fy + fz * fz
    if D2 <= radius * radius:
        return 0.0
    k = radius * radius / D2
    half = radius * math.sqrt(1.0 - k)                            # R'
    # the plane of the eye and the middle line: normal o = w x f / |w x f|
    ox, oy, oz = wy * fz - wz * fy, wz * fx - wx * fz, wx * fy - wy * fx
    inv = 1.0 / math.sqrt(ox * ox + oy * oy + oz * oz)
    ox, oy, oz = ox * inv, oy * inv, oz * inv
    ax, ay, az = ax - k * fx, ay - k * fy, az - k * fz
    bx, by, bz = bx - k * fx, by - k * fy, bz - k * fz
    qax, qay, qaz = _apply(R, ax, ay, az)
    qbx, qby, qbz = _apply(R, bx, by, bz)
    width = 2.0 * half
    if ltc:
        # M^T o with M = (M^-1)^-1: (M^-1 x M^-1 y) / det(M^-1) for o = x cross y, here
        # R^-T o = cofactor(R) o / det(R)
        c00 = R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1]
        c01 = R[1, 2] * R[2, 0] - R[1, 0] * R[2, 2]
        c02 = R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]
        c10 = R[0, 2] * R[2, 1] - R[0, 1] * R[2, 2]
        c11 = R[0, 0] * R[2, 2] - R[0, 2] * R[2, 0]
        c12 = R[0, 1] * R[2, 0] - R[0, 0] * R[2, 1]
        c20 = R[0, 1] * R[1, 2] - R[0, 2] * R[1, 1]
        c21 = R[0, 2] * R[1, 0] - R[0, 0] * R[1, 2]
        c22 = R[0, 0] * R[1, 1] - R[0, 1] * R[1, 0]
        det = R[0, 0] * c00 + R[0, 1] * c01 + R[0, 2] * c02
        mx = (c00 * ox + c01 * oy + c02 * oz) / det
        my = (c10 * ox + c11 * oy + c12 * oz) / det
        mz = (c20 * ox + c21 * oy + c22 * oz) / det
        width /= math.sqrt(mx * mx + my * my + mz * mz)
    # thin next to its distance in the mapped space and above the horizon: the line integral;
    # else the rectangle
    ex, ey, ez = qbx - qax, qby - qay, qbz - qaz
    t = min(1.0, max(0.0, -(qax * ex + qay * ey + qaz * ez) / (ex * ex + ey * ey + ez * ez)))
    cx, cy, cz = qax + t * ex, qay + t * ey, qaz + t * ez
    mox, moy, moz = _apply(R, ox, oy, oz)                 # the mapped ribbon's whole extent
    extent = 2.0 * half * math.sqrt(mox * mox + moy * moy + moz * moz)
    if qaz > 0.0 and qbz > 0.0 and extent < THIN * math.sqrt(cx * cx + cy * cy + cz * cz):
        return line_form_factor(qax, qay, qaz, qbx, qby, qbz, width)
    corners = np.empty((4, 3))
    for i in range(4):
        sx, sy, sz = (ax, ay, az) if i == 0 or i == 3 else (bx, by, bz)
        side = half if i < 2 else -half
        corners[i, 0], corners[i, 1], corners[i, 2] = _apply(R, sx + side * ox, sy + side * oy, sz + side * oz)
    return clipped_form_factor(corners, 4)


# --------------------------------------------------------------------------- the Python API

def tube_axis(p0, p1, radius):
    a, b = _vector(p0, "p0"), _vector(p1, "p1")
    if not np.linalg.norm(b - a) > 0:
        raise ShapeError(f"a tube needs two different end points, not {a.tolist()} twice")
    return a, b, positive_radius(radius, "tube")


def line_irradiance(normal, p0, p1, radius, position=(0.0, 0.0, 0.0)):
    """Lambert's form factor of the tube of `radius` around p0 -> p1 seen from `position`,
    clipped to the hemisphere of `normal`: the thin-ribbon line integral of the rectangle
    the tube shows the point (not exact for a cylinder; see the module docstring)."""
    a, b, radius = tube_axis(p0, p1, radius)
    return float(tube_in(_normal_frame(normal), _vector(position, "position"), a, b, radius, False))


def ltc_line_shade(tables, normal, view, roughness, p0, p1, radius, f0=1.0, f90=1.0,
                   position=(0.0, 0.0, 0.0)):
    """ltc_shade for a unit-radiance tube of `radius` around p0 -> p1: the line integral of
    the clamped cosine along M^-1 of the rectangle it shows the point, times F0 t2.x +
    (F90 - F0) t2.y. f0 may be RGB."""
    a, b, radius = tube_axis(p0, p1, radius)
    R, magnitude, fresnel = _ltc(tables, normal, view, roughness)
    return (tube_in(R, _vector(position, "position"), a, b, radius, True)
            * _fresnel(f0, f90, magnitude, fresnel))
