"""Disk, ellipse and sphere lights: the clamped cosine integrated exactly over an elliptical
cone, horizon included, for Lambert's diffuse (the cone seen from the shading point) and for
the LTC specular (the cone M^-1 makes of it; Heitz & Hill 2017, "Real-Time Line- and
Disk-Light Shading with Linearly Transformed Cosines", section 3).

An ellipse c + u cos t + v sin t (c the centre relative to the eye, u and v conjugate
semi-axes) is seen as the cone x^T Q x <= 0 with Q^-1 = u u^T + v v^T - c c^T; a linear map
M^-1 takes it to the ellipse M^-1 c + M^-1 u cos t + M^-1 v sin t, so one kernel serves
both. In the eigenframe (e1, e2, e3) of M = c c^T - u u^T - v v^T (eigenvalues m3 > 0 >
-m1, -m2; e3 towards c) the cone's section z = 1 is the centred ellipse
p(s) = (L1 cos s, L2 sin s, 1), L1^2 = m1/m3, L2^2 = m2/m3. Lambert's contour integral of
the region (Stokes on the sphere; for straight edges it is polygon.py's edge sum) is

    +---------------------------------------------------------------------------------+
    |  F = 1/(2 pi)  contour  (p x dp) . n / |p|^2                                    |
    |    = 1/(2 pi)  integral (-n1 L2 cos s - n2 L1 sin s + n3 L1 L2) / D(s) ds       |
    |                + (the horizon's chord, an edge of polygon.py's sum)             |
    |  D(s) = A cos^2 s + B sin^2 s,   A = 1 + L1^2,   B = 1 + L2^2                   |
    +---------------------------------------------------------------------------------+

with n = (n1, n2, n3) the normal in the eigenframe. Without the horizon the ellipse's
form factor is n3 L1 L2 / sqrt(A B) (Heitz & Hill's eq. for the elliptical cone). The
horizon n . p >= 0 cuts the section's ellipse along the line n1 x + n2 y + n3 = 0, leaving
the arc s in [sigma - beta, sigma + beta], sigma = atan2(n2 L2, n1 L1),
cos beta = -n3 / sqrt((n1 L1)^2 + (n2 L2)^2), and each term of the arc has a primitive:

    +---------------------------------------------------------------------------------+
    |  integral ds / D       = Phi(s) / sqrt(A B),                                     |
    |      Phi(s) = s + atan2((sqrt B - sqrt A) sin s cos s, sqrt A cos^2 s + sqrt B sin^2 s) |
    |  integral cos s / D ds =  (sin s / A) h(((B - A)/A) sin^2 s)                     |
    |  integral sin s / D ds = -(cos s / B) h(((A - B)/B) cos^2 s)                     |
    |      h(z) = atan(sqrt z)/sqrt z  (z > 0),  atanh(sqrt -z)/sqrt -z  (z < 0)      |
    +---------------------------------------------------------------------------------+

so the clipped integral is closed form too (Heitz & Hill approximate this clip with the
sphere table; here it is exact). The eigenvalue m3 comes from the characteristic cubic
(trigonometric solution, then two Newton steps with det M = (c . (u x v))^2, which stays
accurate for small, distant lights), e3 from the adjugate of M - m3 I, m1 and m2 from the
2 x 2 block of M in the plane orthogonal to e3.

A sphere of radius r at distance d is seen as the cap of half-angle asin(r/d): the cone of
its tangent circle, the disk of centre (1 - r^2/d^2)(centre - eye) and radius
r sqrt(d^2 - r^2)/d facing the eye. Lambert's results are exact for disks, ellipses and
spheres (a point inside a sphere sees it everywhere: 1); the LTC's are exact given the
tables, as polygon.py's.
"""
import math

import numpy as np
from numba import njit

from ..config import NJIT
from ..errors import ShapeError
from .polygon import ltc_inputs, shading_frame

FLAT = 1e-12      # |c . (u x v)| below FLAT |c| |u| |v|: the eye is in the ellipse's plane


@njit(**NJIT)
def _h(z):
    """atan(sqrt z)/sqrt z for z > 0, atanh(sqrt -z)/sqrt -z for -1 < z < 0, 1 at 0."""
    if abs(z) < 1e-4:
        return 1.0 - z / 3.0 + z * z / 5.0
    if z > 0.0:
        s = math.sqrt(z)
        return math.atan(s) / s
    s = math.sqrt(-z)
    return math.atanh(s) / s


@njit(**NJIT)
def _largest_eigenvalue(m00, m01, m02, m11, m12, m22, det):
    """The largest eigenvalue of the symmetric 3 x 3 matrix (trigonometric solution of its
    characteristic cubic, Smith 1961), polished by two Newton steps on the cubic whose
    constant term is `det`."""
    q = (m00 + m11 + m22) / 3.0
    off = m01 * m01 + m02 * m02 + m12 * m12
    p = math.sqrt(((m00 - q) ** 2 + (m11 - q) ** 2 + (m22 - q) ** 2 + 2.0 * off) / 6.0)
    if p <= 0.0:
        return q
    b00, b11, b22 = (m00 - q) / p, (m11 - q) / p, (m22 - q) / p
    b01, b02, b12 = m01 / p, m02 / p, m12 / p
    r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
               + b02 * (b01 * b12 - b11 * b02))
    x = q + 2.0 * p * math.cos(math.acos(min(1.0, max(-1.0, r))) / 3.0)
    trace = 3.0 * q
    minors = m00 * m11 - m01 * m01 + m00 * m22 - m02 * m02 + m11 * m22 - m12 * m12
    for _ in range(2):
        f = ((x - trace) * x + minors) * x - det
        slope = (3.0 * x - 2.0 * trace) * x + minors
        if slope != 0.0:
            x -= f / slope
    return x


@njit(**NJIT)
def ellipse_form_factor(cx, cy, cz, ux, uy, uz, vx, vy, vz):
    """(1/pi) x the integral of max(0, z) over the directions of the ellipse c + u cos t +
    v sin t seen from the origin, clipped to z >= 0 (the frame's z is the normal); either
    orientation (the lights are two-sided)."""
    wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    det_b = cx * wx + cy * wy + cz * wz
    size = (math.sqrt(cx * cx + cy * cy + cz * cz) * math.sqrt(ux * ux + uy * uy + uz * uz)
            * math.sqrt(vx * vx + vy * vy + vz * vz))
    if not abs(det_b) > FLAT * size:
        return 0.0
    # M = c c^T - u u^T - v v^T and its eigenvalue m3 > 0
    m00 = cx * cx - ux * ux - vx * vx
    m01 = cx * cy - ux * uy - vx * vy
    m02 = cx * cz - ux * uz - vx * vz
    m11 = cy * cy - uy * uy - vy * vy
    m12 = cy * cz - uy * uz - vy * vz
    m22 = cz * cz - uz * uz - vz * vz
    m3 = _largest_eigenvalue(m00, m01, m02, m11, m12, m22, det_b * det_b)
    if not m3 > 0.0:
        return 0.0
    # e3: the largest cross product of two rows of M - m3 I (its adjugate's column), towards c
    r0x, r0y, r0z = m00 - m3, m01, m02
    r1x, r1y, r1z = m01, m11 - m3, m12
    r2x, r2y, r2z = m02, m12, m22 - m3
    ax, ay, az = r0y * r1z - r0z * r1y, r0z * r1x - r0x * r1z, r0x * r1y - r0y * r1x
    bx, by, bz = r0y * r2z - r0z * r2y, r0z * r2x - r0x * r2z, r0x * r2y - r0y * r2x
    dx, dy, dz = r1y * r2z - r1z * r2y, r1z * r2x - r1x * r2z, r1x * r2y - r1y * r2x
    la, lb, ld = ax * ax + ay * ay + az * az, bx * bx + by * by + bz * bz, dx * dx + dy * dy + dz * dz
    if lb > la and lb >= ld:
        ax, ay, az, la = bx, by, bz, lb
    elif ld > la:
        ax, ay, az, la = dx, dy, dz, ld
    if not la > 0.0:
        return 0.0
    inv = 1.0 / math.sqrt(la)
    if ax * cx + ay * cy + az * cz < 0.0:
        inv = -inv
    e3x, e3y, e3z = ax * inv, ay * inv, az * inv
    # an orthonormal pair orthogonal to e3 (Duff et al. 2017)
    sign = 1.0 if e3z >= 0.0 else -1.0
    a = -1.0 / (sign + e3z)
    b = e3x * e3y * a
    p1x, p1y, p1z = 1.0 + sign * e3x * e3x * a, sign * b, -sign * e3x
    p2x, p2y, p2z = b, sign + e3y * e3y * a, -e3y
    # the 2 x 2 block of M in that plane, from the projected vectors (no cancellation)
    c1, c2 = p1x * cx + p1y * cy + p1z * cz, p2x * cx + p2y * cy + p2z * cz
    u1, u2 = p1x * ux + p1y * uy + p1z * uz, p2x * ux + p2y * uy + p2z * uz
    v1, v2 = p1x * vx + p1y * vy + p1z * vz, p2x * vx + p2y * vy + p2z * vz
    n00 = c1 * c1 - u1 * u1 - v1 * v1
    n01 = c1 * c2 - u1 * u2 - v1 * v2
    n11 = c2 * c2 - u2 * u2 - v2 * v2
    mean = 0.5 * (n00 + n11)
    radius = math.sqrt(0.25 * (n00 - n11) ** 2 + n01 * n01)
    theta = 0.5 * math.atan2(2.0 * n01, n00 - n11)
    L1 = math.sqrt(max(0.0, -(mean + radius)) / m3)          # along e1 = cos p1 + sin p2
    L2 = math.sqrt(max(0.0, -(mean - radius)) / m3)          # along e2 = -sin p1 + cos p2
    ct, st = math.cos(theta), math.sin(theta)
    n1 = ct * p1z + st * p2z
    n2 = -st * p1z + ct * p2z
    n3 = e3z
    return _clipped_cone(L1, L2, n1, n2, n3)


@njit(**NJIT)
def _clipped_cone(L1, L2, n1, n2, n3):
    """The boxed contour integral for the section p(s) = (L1 cos s, L2 sin s, 1) and the
    normal (n1, n2, n3) of the eigenframe."""
    A = 1.0 + L1 * L1
    B = 1.0 + L2 * L2
    sA, sB = math.sqrt(A), math.sqrt(B)
    R = math.sqrt((n1 * L1) ** 2 + (n2 * L2) ** 2)
    if n3 >= R:
        return n3 * L1 * L2 / (sA * sB)
    if n3 <= -R:
        return 0.0
    sigma = math.atan2(n2 * L2, n1 * L1)
    beta = math.acos(min(1.0, max(-1.0, -n3 / R)))
    s0, s1 = sigma - beta, sigma + beta
    sin0, cos0, sin1, cos1 = math.sin(s0), math.cos(s0), math.sin(s1), math.cos(s1)
    int_cos = (sin1 * _h((B - A) / A * sin1 * sin1) - sin0 * _h((B - A) / A * sin0 * sin0)) / A
    int_sin = -(cos1 * _h((A - B) / B * cos1 * cos1) - cos0 * _h((A - B) / B * cos0 * cos0)) / B
    phi = (s1 - s0 + math.atan2((sB - sA) * sin1 * cos1, sA * cos1 * cos1 + sB * sin1 * sin1)
           - math.atan2((sB - sA) * sin0 * cos0, sA * cos0 * cos0 + sB * sin0 * sin0))
    arc = -n1 * L2 * int_cos - n2 * L1 * int_sin + n3 * L1 * L2 * phi / (sA * sB)
    # the chord along the horizon, from p(s1) back to p(s0): both ends have n . p = 0
    ax, ay = L1 * cos1, L2 * sin1
    bx, by = L1 * cos0, L2 * sin0
    cross_n = (ay - by) * n1 + (bx - ax) * n2 + (ax * by - ay * bx) * n3
    chord = math.atan2(cross_n, ax * bx + ay * by + 1.0)
    return max(0.0, (arc + chord) / (2.0 * math.pi))


@njit(**NJIT)
def ltc_basis(t1_table, t2_table, n, v, roughness):
    """(the 3 x 3 map from world vectors to the LTC's space, M^-1 times the shading frame;
    t2.x; t2.y) for normal n and view v (unit), as polygon.ltc_terms sets them up."""
    t1, t2, f = ltc_inputs(t1_table, t2_table, n, v, roughness)
    out = np.empty((3, 3))
    for c in range(3):
        # M^-1 = [[x, 0, z], [0, 1, 0], [y, 0, w]]
        out[0, c] = t1[0] * f[0, c] + t1[2] * f[2, c]
        out[1, c] = f[1, c]
        out[2, c] = t1[1] * f[0, c] + t1[3] * f[2, c]
    return out, t2[0], t2[1]


@njit(**NJIT)
def _apply(R, x, y, z):
    return (R[0, 0] * x + R[0, 1] * y + R[0, 2] * z, R[1, 0] * x + R[1, 1] * y + R[1, 2] * z,
            R[2, 0] * x + R[2, 1] * y + R[2, 2] * z)


@njit(**NJIT)
def ellipse_in(R, p, c, u, v):
    """ellipse_form_factor of the ellipse (centre c, semi-axes u, v; world) seen from p,
    mapped by R (the normal's frame for Lambert, ltc_basis for the LTC)."""
    cx, cy, cz = _apply(R, c[0] - p[0], c[1] - p[1], c[2] - p[2])
    ux, uy, uz = _apply(R, u[0], u[1], u[2])
    vx, vy, vz = _apply(R, v[0], v[1], v[2])
    return ellipse_form_factor(cx, cy, cz, ux, uy, uz, vx, vy, vz)


@njit(**NJIT)
def sphere_in(R, p, centre, radius):
    """ellipse_in of the disk the sphere shows p (its tangent circle); 1 from inside it."""
    dx, dy, dz = centre[0] - p[0], centre[1] - p[1], centre[2] - p[2]
    d2 = dx * dx + dy * dy + dz * dz
    if d2 <= radius * radius:
        return 1.0
    k = 1.0 - radius * radius / d2
    rho = radius * math.sqrt(k)
    d = math.sqrt(d2)
    wx, wy, wz = dx / d, dy / d, dz / d
    # two orthogonal radii of the tangent circle (Duff et al. 2017)
    sign = 1.0 if wz >= 0.0 else -1.0
    a = -1.0 / (sign + wz)
    b = wx * wy * a
    cx, cy, cz = _apply(R, k * dx, k * dy, k * dz)
    ux, uy, uz = _apply(R, rho * (1.0 + sign * wx * wx * a), rho * sign * b, -rho * sign * wx)
    vx, vy, vz = _apply(R, rho * b, rho * (sign + wy * wy * a), -rho * wy)
    return ellipse_form_factor(cx, cy, cz, ux, uy, uz, vx, vy, vz)


# --------------------------------------------------------------------------- the Python API

def _vector(x, name):
    x = np.asarray(x, np.float64).reshape(-1)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise ShapeError(f"{name} must be three finite numbers, not {x.tolist()}")
    return x


def _unit(x, name):
    x = _vector(x, name)
    length = np.linalg.norm(x)
    if not length > 0:
        raise ShapeError(f"{name} must be a non-zero vector")
    return x / length


def _fresnel(f0, f90, magnitude, fresnel):
    f0 = np.asarray(f0, np.float64)
    return f0 * magnitude + (f90 - f0) * fresnel


def ellipse_axes(center, axis_u, axis_v):
    c, u, v = _vector(center, "center"), _vector(axis_u, "axis_u"), _vector(axis_v, "axis_v")
    if not np.linalg.norm(np.cross(u, v)) > 1e-12 * max(np.dot(u, u), np.dot(v, v), 1e-300):
        raise ShapeError(f"an ellipse needs two non-zero, non-parallel semi-axes (axis_u {u.tolist()}, "
                         f"axis_v {v.tolist()}): a zero-radius or flattened disk emits nothing")
    return c, u, v


def positive_radius(radius, what):
    radius = float(radius)
    if not (radius > 0 and math.isfinite(radius)):
        raise ShapeError(f"a {what} needs a radius > 0, not {radius}")
    return radius


def _normal_frame(normal):
    n = _unit(normal, "normal")
    return shading_frame(n[0], n[1], n[2], n[0], n[1], n[2])


def _ltc(tables, normal, view, roughness):
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in tables)
    return ltc_basis(t1, t2, _unit(normal, "normal"), _unit(view, "view"), float(roughness))


def disk_irradiance(normal, center, axis_u, axis_v, position=(0.0, 0.0, 0.0)):
    """Lambert's form factor of the ellipse center + axis_u cos t + axis_v sin t (a disk when
    the semi-axes are equal and orthogonal) seen from `position` with normal `normal`,
    clipped to its hemisphere: E/pi per unit radiance (exact)."""
    c, u, v = ellipse_axes(center, axis_u, axis_v)
    return float(ellipse_in(_normal_frame(normal), _vector(position, "position"), c, u, v))


def sphere_irradiance(normal, center, radius, position=(0.0, 0.0, 0.0)):
    """Lambert's form factor of a sphere (its visible cap) seen from `position`, clipped to the
    hemisphere of `normal` (exact; 1 inside the sphere)."""
    return float(sphere_in(_normal_frame(normal), _vector(position, "position"),
                           _vector(center, "center"), positive_radius(radius, "sphere")))


def ltc_disk_shade(tables, normal, view, roughness, center, axis_u, axis_v, f0=1.0, f90=1.0,
                   position=(0.0, 0.0, 0.0)):
    """ltc_shade for a unit-radiance ellipse (centre, semi-axes axis_u and axis_v; a disk when
    they are equal and orthogonal): the cone M^-1 makes of it integrated exactly, clipped to
    the horizon, times F0 t2.x + (F90 - F0) t2.y. f0 may be RGB."""
    c, u, v = ellipse_axes(center, axis_u, axis_v)
    R, magnitude, fresnel = _ltc(tables, normal, view, roughness)
    return ellipse_in(R, _vector(position, "position"), c, u, v) * _fresnel(f0, f90, magnitude, fresnel)


def ltc_sphere_shade(tables, normal, view, roughness, center, radius, f0=1.0, f90=1.0,
                     position=(0.0, 0.0, 0.0)):
    """ltc_shade for a unit-radiance sphere, shaded as the disk that faces the shading point
    and spans the sphere's cap (its tangent circle)."""
    R, magnitude, fresnel = _ltc(tables, normal, view, roughness)
    return (sphere_in(R, _vector(position, "position"), _vector(center, "center"),
                      positive_radius(radius, "sphere")) * _fresnel(f0, f90, magnitude, fresnel))
