"""Polygonal lights: Lambert's closed form for the diffuse part, and the LTC evaluation a
shader does for GGX specular (Heitz et al. 2016), both exact given the tables.

Lambert (form factor of a polygon seen from a point, clipped to the hemisphere of n):

    +--------------------------------------------------------------------------+
    |  F = 1/(2 pi)  sum_i  acos(l_i . l_i+1)  (l_i x l_i+1) / |l_i x l_i+1| . n |
    +--------------------------------------------------------------------------+

over the edges of the polygon after clipping to the plane n . l = 0, l_i the unit directions
to its vertices. F is E/pi for a light of unit radiance (envbake's convention for
irradiance), so a white Lambertian surface reflects F L. The sum's sign follows the winding;
lights here are two-sided (|F|, as in Heitz's demos).

LTC specular (SPEC.md "Polygonal lights"): in the shading frame T1 = normalize(v - n (v.n)),
T2 = n x T1, n, the polygon is transformed by M^-1 (table 1, bilinear at
uv = (roughness, sqrt(1 - NoV)) (N-1)/N + 0.5/N), clipped and integrated as above:

    +--------------------------------------------------------------------------+
    |  specular = F(M^-1 polygon) (F0 t2.x + (F90 - F0) t2.y)                   |
    +--------------------------------------------------------------------------+

The @njit functions are the kernels (the area-light preview shades every pixel with them);
the functions at the end are their numpy-facing wrappers, the Python API.
"""
import math

import numpy as np
from numba import njit

from ..config import NJIT
from ..sphere.sampling import sample_ggx_visible_normal
from .brdf import smith_lambda

MAX_VERTICES = 16


@njit(**NJIT)
def clip_to_hemisphere(points, count, ax, ay, az):
    """Sutherland-Hodgman: the first `count` vertices of `points` (K, 3) clipped to the
    half-space a.x >= 0 (a plane through the eye); (vertices (<= count + 1, 3), their count)."""
    out = np.empty((count + 1, 3))
    k = 0
    for i in range(count):
        j = (i + 1) % count
        da = points[i, 0] * ax + points[i, 1] * ay + points[i, 2] * az
        db = points[j, 0] * ax + points[j, 1] * ay + points[j, 2] * az
        if da >= 0.0:
            out[k] = points[i]
            k += 1
        if (da >= 0.0) != (db >= 0.0):
            t = da / (da - db)
            for c in range(3):
                out[k, c] = points[i, c] + t * (points[j, c] - points[i, c])
            k += 1
    return out, k


@njit(**NJIT)
def clipped_form_factor(points, count):
    """|F| of the first `count` vertices of `points` (K, 3), given in a frame whose z is the
    normal: clipped to z >= 0 (Sutherland-Hodgman), its edges integrated exactly."""
    q, k = clip_to_hemisphere(points, count, 0.0, 0.0, 1.0)
    total = 0.0
    for i in range(k):
        ax, ay, az = q[i, 0], q[i, 1], q[i, 2]
        bx, by, bz = q[(i + 1) % k, 0], q[(i + 1) % k, 1], q[(i + 1) % k, 2]
        la = math.sqrt(ax * ax + ay * ay + az * az)
        lb = math.sqrt(bx * bx + by * by + bz * bz)
        if la == 0.0 or lb == 0.0:
            continue
        ax, ay, az = ax / la, ay / la, az / la
        bx, by, bz = bx / lb, by / lb, bz / lb
        cz = ax * by - ay * bx
        cx = ay * bz - az * by
        cy = az * bx - ax * bz
        s = math.sqrt(cx * cx + cy * cy + cz * cz)
        if s > 1e-300:
            total += cz * math.acos(min(1.0, max(-1.0, ax * bx + ay * by + az * bz))) / s
    return abs(total) / (2.0 * math.pi)


@njit(**NJIT)
def shading_frame(nx, ny, nz, vx, vy, vz):
    """Rows T1, T2, n: T1 towards the view (any tangent when the view is within 1e-4 of n)."""
    d = vx * nx + vy * ny + vz * nz
    tx, ty, tz = vx - d * nx, vy - d * ny, vz - d * nz
    if tx * tx + ty * ty + tz * tz <= 1e-8:
        if abs(nx) < 0.9:
            tx, ty, tz = 0.0, nz, -ny            # n x (1, 0, 0)
        else:
            tx, ty, tz = -nz, 0.0, nx            # n x (0, 1, 0)
    inv = 1.0 / math.sqrt(tx * tx + ty * ty + tz * tz)
    f = np.empty((3, 3))
    f[0, 0], f[0, 1], f[0, 2] = tx * inv, ty * inv, tz * inv
    f[1, 0] = ny * f[0, 2] - nz * f[0, 1]
    f[1, 1] = nz * f[0, 0] - nx * f[0, 2]
    f[1, 2] = nx * f[0, 1] - ny * f[0, 0]
    f[2, 0], f[2, 1], f[2, 2] = nx, ny, nz
    return f


@njit(**NJIT)
def table_lookup(table, roughness, NoV, out):
    """Bilinear lookup of an LTC table (N, N, 4) at uv = (roughness, sqrt(1 - NoV))
    (N-1)/N + 0.5/N into out (4,), as a GPU with linear filtering and clamp-to-edge does."""
    n = table.shape[0]
    fx = min(max(roughness, 0.0), 1.0) * (n - 1)
    fy = math.sqrt(max(0.0, 1.0 - min(max(NoV, 0.0), 1.0))) * (n - 1)
    x0 = min(int(fx), n - 2)
    y0 = min(int(fy), n - 2)
    ax = fx - x0
    ay = fy - y0
    for c in range(4):
        top = table[y0, x0, c] * (1.0 - ax) + table[y0, x0 + 1, c] * ax
        bottom = table[y0 + 1, x0, c] * (1.0 - ax) + table[y0 + 1, x0 + 1, c] * ax
        out[c] = top * (1.0 - ay) + bottom * ay


@njit(**NJIT)
def ltc_inputs(t1_table, t2_table, n, v, roughness):
    """(t1, t2, f): the two tables' texels at (roughness, n.v) and the shading frame's rows
    for normal n and view v (unit vectors)."""
    NoV = min(max(n[0] * v[0] + n[1] * v[1] + n[2] * v[2], 0.0), 1.0)
    t1 = np.empty(4)
    t2 = np.empty(4)
    table_lookup(t1_table, roughness, NoV, t1)
    table_lookup(t2_table, roughness, NoV, t2)
    return t1, t2, shading_frame(n[0], n[1], n[2], v[0], v[1], v[2])


@njit(**NJIT)
def ltc_terms(t1_table, t2_table, n, v, p, roughness, verts):
    """(LTC form factor, t2.x, t2.y) of the polygon `verts` (K, 3) at position p, normal n,
    view v (unit vectors)."""
    t1, t2, f = ltc_inputs(t1_table, t2_table, n, v, roughness)
    count = verts.shape[0]
    local = np.empty((count, 3))
    for i in range(count):
        dx, dy, dz = verts[i, 0] - p[0], verts[i, 1] - p[1], verts[i, 2] - p[2]
        a = f[0, 0] * dx + f[0, 1] * dy + f[0, 2] * dz
        b = f[1, 0] * dx + f[1, 1] * dy + f[1, 2] * dz
        c = f[2, 0] * dx + f[2, 1] * dy + f[2, 2] * dz
        # M^-1 = [[x, 0, z], [0, 1, 0], [y, 0, w]]
        local[i, 0] = t1[0] * a + t1[2] * c
        local[i, 1] = b
        local[i, 2] = t1[1] * a + t1[3] * c
    return clipped_form_factor(local, count), t2[0], t2[1]


@njit(**NJIT)
def lambert_form_factor(n, p, verts):
    """Lambert's |F| of the polygon `verts` seen from p with normal n (any tangent frame)."""
    f = shading_frame(n[0], n[1], n[2], n[0], n[1], n[2])
    count = verts.shape[0]
    local = np.empty((count, 3))
    for i in range(count):
        d0, d1, d2 = verts[i, 0] - p[0], verts[i, 1] - p[1], verts[i, 2] - p[2]
        for r in range(3):
            local[i, r] = f[r, 0] * d0 + f[r, 1] * d1 + f[r, 2] * d2
    return clipped_form_factor(local, count)


@njit(**NJIT)
def ray_hits_quad(ox, oy, oz, dx, dy, dz, quad):
    """Whether the ray o + t d, t > 0, passes through the planar convex quad (4, 3)."""
    e1 = quad[1] - quad[0]
    e2 = quad[3] - quad[0]
    nx = e1[1] * e2[2] - e1[2] * e2[1]
    ny = e1[2] * e2[0] - e1[0] * e2[2]
    nz = e1[0] * e2[1] - e1[1] * e2[0]
    denom = nx * dx + ny * dy + nz * dz
    if denom == 0.0:
        return False
    t = (nx * (quad[0, 0] - ox) + ny * (quad[0, 1] - oy) + nz * (quad[0, 2] - oz)) / denom
    if t <= 0.0:
        return False
    hx, hy, hz = ox + t * dx, oy + t * dy, oz + t * dz
    sign = 0.0
    for i in range(4):
        a = quad[i]
        b = quad[(i + 1) % 4]
        ex, ey, ez = b[0] - a[0], b[1] - a[1], b[2] - a[2]
        px, py, pz = hx - a[0], hy - a[1], hz - a[2]
        s = nx * (ey * pz - ez * py) + ny * (ez * px - ex * pz) + nz * (ex * py - ey * px)
        if i == 0:
            sign = s
        elif s * sign < 0.0:
            return False
    return True


@njit(**NJIT)
def ggx_quad_quadrature(n, v, p, alpha, quad, grid, f0):
    """The integral of f (n.l) over the quad's solid angle by quadrature of the visible-normal
    warp on a grid x grid lattice (f (n.l) / pdf = G2/G1 F), the brute force the preview
    shows beside the LTC."""
    f = shading_frame(n[0], n[1], n[2], v[0], v[1], v[2])
    vx = f[0, 0] * v[0] + f[0, 1] * v[1] + f[0, 2] * v[2]
    vz = f[2, 0] * v[0] + f[2, 1] * v[1] + f[2, 2] * v[2]
    if vz <= 0.0:
        return 0.0
    lam_v = smith_lambda(vz, alpha)
    total = 0.0
    for j in range(grid):
        for i in range(grid):
            hx, hy, hz = sample_ggx_visible_normal(vx, 0.0, vz, (i + 0.5) / grid, (j + 0.5) / grid, alpha)
            VoH = vx * hx + vz * hz
            lx, ly, lz = 2.0 * VoH * hx - vx, 2.0 * VoH * hy, 2.0 * VoH * hz
            lz -= vz
            if lz <= 0.0 or VoH <= 0.0:
                continue
            wx = f[0, 0] * lx + f[1, 0] * ly + f[2, 0] * lz
            wy = f[0, 1] * lx + f[1, 1] * ly + f[2, 1] * lz
            wz = f[0, 2] * lx + f[1, 2] * ly + f[2, 2] * lz
            if ray_hits_quad(p[0], p[1], p[2], wx, wy, wz, quad):
                x = 1.0 - VoH
                fresnel = f0 + (1.0 - f0) * x * x * x * x * x
                total += fresnel * (1.0 + lam_v) / (1.0 + lam_v + smith_lambda(lz, alpha))
    return total / (grid * grid)


# --------------------------------------------------------------------------- the Python API

def _unit(x):
    x = np.asarray(x, np.float64)
    return x / np.linalg.norm(x)


def _vertices(vertices):
    v = np.ascontiguousarray(vertices, np.float64).reshape(-1, 3)
    if not 3 <= len(v) <= MAX_VERTICES:
        raise ValueError(f"a polygon has 3 to {MAX_VERTICES} vertices, not {len(v)}")
    return v


def polygon_irradiance(normal, vertices, position=(0.0, 0.0, 0.0)):
    """Lambert's form factor of a polygon (vertices (K, 3), in order) seen from `position`
    with normal `normal`, clipped to its hemisphere: E/pi per unit radiance (exact)."""
    return float(lambert_form_factor(_unit(normal), np.asarray(position, np.float64),
                                     _vertices(vertices)))


def ltc_shade(tables, normal, view, roughness, vertices, f0=1.0, f90=1.0, position=(0.0, 0.0, 0.0)):
    """What a shader computes for a polygonal light of unit radiance with GGX specular:
    M^-1 from table 1, the polygon in the shading frame transformed by it, clipped to the
    horizon, its edge integral, times F0 t2.x + (F90 - F0) t2.y. f0 may be RGB."""
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in tables)
    ff, magnitude, fresnel = ltc_terms(t1, t2, _unit(normal), _unit(view),
                                       np.asarray(position, np.float64), float(roughness),
                                       _vertices(vertices))
    f0 = np.asarray(f0, np.float64)
    return ff * (f0 * magnitude + (f90 - f0) * fresnel)
