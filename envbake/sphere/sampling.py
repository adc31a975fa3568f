"""Deterministic sample sets and warps: Hammersley points, GGX and uniform hemisphere.

Each warp comes with its pdf (pbrt's convention of triples; the inverse is in the tests).
"""
import math

from numba import njit

from ..config import NJIT


@njit(**NJIT)
def radical_inverse2(i):
    """Van der Corput radical inverse of i in base 2, exact in float64 for i < 2^32."""
    bits = 0
    for _ in range(32):
        bits = (bits << 1) | (i & 1)
        i >>= 1
    return bits * 2.3283064365386963e-10   # / 2^32


@njit(**NJIT)
def hammersley(i, n):
    """The i-th of n Hammersley points, ((i + 1/2)/n, radical_inverse2(i)), in (0, 1)^2."""
    return (i + 0.5) / n, radical_inverse2(i)


@njit(**NJIT)
def sample_ggx_half_vector(u1, u2, alpha):
    """Half vector h (tangent frame, +z = n) distributed as D(h) (n.h) (Walter et al. 2007):
    cos^2(theta) = (1 - u1) / (1 + (a^2 - 1) u1), phi = 2 pi u2."""
    a2 = alpha * alpha
    cos2 = (1.0 - u1) / (1.0 + (a2 - 1.0) * u1)
    cos_t = math.sqrt(cos2)
    sin_t = math.sqrt(max(0.0, 1.0 - cos2))
    phi = 2.0 * math.pi * u2
    return sin_t * math.cos(phi), sin_t * math.sin(phi), cos_t


@njit(**NJIT)
def ggx_half_vector_pdf(NoH, alpha):
    """pdf of sample_ggx_half_vector over the solid angle of h: D(h) (n.h)."""
    a2 = alpha * alpha
    f = NoH * NoH * (a2 - 1.0) + 1.0
    return a2 / (math.pi * f * f) * NoH


@njit(**NJIT)
def invert_ggx_half_vector(hx, hy, hz, alpha):
    """(u1, u2) that sample_ggx_half_vector maps to h."""
    a2 = alpha * alpha
    cos2 = hz * hz
    u1 = (1.0 - cos2) / (1.0 + cos2 * (a2 - 1.0))
    phi = math.atan2(hy, hx)
    if phi < 0.0:
        phi += 2.0 * math.pi
    return u1, phi / (2.0 * math.pi)


@njit(**NJIT)
def sample_uniform_hemisphere(u1, u2):
    """Direction uniform over the +z hemisphere: z = u1, phi = 2 pi u2 (pdf 1 / (2 pi))."""
    z = u1
    r = math.sqrt(max(0.0, 1.0 - z * z))
    phi = 2.0 * math.pi * u2
    return r * math.cos(phi), r * math.sin(phi), z


@njit(**NJIT)
def fibonacci_lattice(i, n):
    """The i-th of n points of the Fibonacci lattice ((i + 1/2)/n, frac(i / golden ratio))."""
    return (i + 0.5) / n, (i * 0.6180339887498949) % 1.0


@njit(**NJIT)
def sample_ggx_visible_normal(vx, vy, vz, u1, u2, alpha):
    """Half vector h distributed as GGX's visible normals from v (Heitz 2018, "Sampling the
    GGX Distribution of Visible Normals"): pdf(h) = G1(v) max(0, v.h) D(h) / (n.v)."""
    r = math.sqrt(u1)
    phi = 2.0 * math.pi * u2
    return visible_normal_from_disc(vx, vy, vz, r * math.cos(phi), r * math.sin(phi), alpha)


@njit(**NJIT)
def visible_normal_from_disc(vx, vy, vz, p1, p2, alpha):
    """Heitz 2018's warp from a point (p1, p2) of the unit disc to a visible normal."""
    # the view direction in the hemisphere configuration (alpha = 1)
    hx, hy, hz = alpha * vx, alpha * vy, vz
    inv = 1.0 / math.sqrt(hx * hx + hy * hy + hz * hz)
    hx, hy, hz = hx * inv, hy * inv, hz * inv
    lensq = hx * hx + hy * hy
    if lensq > 0.0:
        il = 1.0 / math.sqrt(lensq)
        t1x, t1y, t1z = -hy * il, hx * il, 0.0
    else:
        t1x, t1y, t1z = 1.0, 0.0, 0.0
    t2x = hy * t1z - hz * t1y
    t2y = hz * t1x - hx * t1z
    t2z = hx * t1y - hy * t1x
    s = 0.5 * (1.0 + hz)
    p2 = (1.0 - s) * math.sqrt(max(0.0, 1.0 - p1 * p1)) + s * p2
    p3 = math.sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2))
    nx = p1 * t1x + p2 * t2x + p3 * hx
    ny = p1 * t1y + p2 * t2y + p3 * hy
    nz = p1 * t1z + p2 * t2z + p3 * hz
    # back to the ellipsoid configuration
    ex, ey, ez = alpha * nx, alpha * ny, max(0.0, nz)
    inv = 1.0 / math.sqrt(ex * ex + ey * ey + ez * ez)
    return ex * inv, ey * inv, ez * inv


@njit(**NJIT)
def smith_g1_ggx(NoV, alpha):
    """Smith masking of GGX: 2 NoV / (NoV + sqrt(a^2 + (1 - a^2) NoV^2))."""
    a2 = alpha * alpha
    return 2.0 * NoV / (NoV + math.sqrt(a2 + (1.0 - a2) * NoV * NoV))
