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
"""
import math

import numpy as np


def clip_to_horizon(points):
    """The polygon (K, 3) clipped to z >= 0 (Sutherland-Hodgman on the plane z = 0)."""
    out = []
    k = len(points)
    for i in range(k):
        a, b = points[i], points[(i + 1) % k]
        if a[2] >= 0:
            out.append(a)
        if (a[2] >= 0) != (b[2] >= 0):
            t = a[2] / (a[2] - b[2])
            out.append(a + t * (b - a))
    return np.array(out).reshape(-1, 3)


def vector_form_factor(points):
    """sum_i acos(l_i . l_i+1) normalize(l_i x l_i+1) / (2 pi) of a polygon (K, 3) in front of
    the origin (the vector irradiance of a unit-radiance polygon, divided by pi)."""
    if len(points) < 3:
        return np.zeros(3)
    l = points / np.linalg.norm(points, axis=1, keepdims=True)
    m = np.roll(l, -1, axis=0)
    cosine = np.clip(np.einsum("ij,ij->i", l, m), -1.0, 1.0)
    cross = np.cross(l, m)
    norm = np.linalg.norm(cross, axis=1)
    ok = norm > 1e-300
    theta = np.arccos(cosine)
    return (cross[ok] * (theta[ok] / norm[ok])[:, None]).sum(0) / (2.0 * math.pi)


def frame(normal, view=None):
    """Rows T1, T2, n of the shading frame (T1 towards the view, or any tangent)."""
    n = np.asarray(normal, np.float64)
    n = n / np.linalg.norm(n)
    if view is not None:
        v = np.asarray(view, np.float64)
        t1 = v - n * (v @ n)
    else:
        t1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    if t1 @ t1 <= 1e-8:                  # view (within 1e-4) along the normal: any tangent
        t1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    t1 = t1 / np.linalg.norm(t1)
    return np.stack([t1, np.cross(n, t1), n])


def polygon_form_factor(local):
    """|F| of a polygon (K, 3) given in a frame whose z is the normal: clipped, integrated."""
    return abs(float(vector_form_factor(clip_to_horizon(np.asarray(local, np.float64)))[2]))


def polygon_irradiance(normal, vertices, position=(0.0, 0.0, 0.0)):
    """Lambert's form factor of a polygon (vertices (K, 3), in order) seen from `position`
    with normal `normal`, clipped to its hemisphere: E/pi per unit radiance (exact)."""
    f = frame(normal)
    return polygon_form_factor((np.asarray(vertices, np.float64) - position) @ f.T)


def table_lookup(table, roughness, NoV):
    """Bilinear lookup of an LTC table (N, N, 4) at uv = (roughness, sqrt(1 - NoV))
    (N-1)/N + 0.5/N, as a GPU with linear filtering and clamp-to-edge does."""
    n = table.shape[0]
    fx = min(max(roughness, 0.0), 1.0) * (n - 1)
    fy = math.sqrt(max(0.0, 1.0 - min(max(NoV, 0.0), 1.0))) * (n - 1)
    x0, y0 = min(int(fx), n - 2), min(int(fy), n - 2)
    ax, ay = fx - x0, fy - y0
    top = table[y0, x0] * (1 - ax) + table[y0, x0 + 1] * ax
    bottom = table[y0 + 1, x0] * (1 - ax) + table[y0 + 1, x0 + 1] * ax
    return (top * (1 - ay) + bottom * ay).astype(np.float64)


def inverse_matrix(t1):
    """M^-1 = [[x, 0, z], [0, 1, 0], [y, 0, w]] of a table-1 texel (x, y, z, w)."""
    x, y, z, w = t1
    return np.array([[x, 0.0, z], [0.0, 1.0, 0.0], [y, 0.0, w]])


def ltc_shade(tables, normal, view, roughness, vertices, f0=1.0, f90=1.0, position=(0.0, 0.0, 0.0)):
    """What a shader computes for a polygonal light of unit radiance with GGX specular:
    M^-1 from table 1, the polygon in the shading frame transformed by it, clipped to the
    horizon, its edge integral, times F0 t2.x + (F90 - F0) t2.y. f0 may be RGB."""
    t1_table, t2_table = tables
    n = np.asarray(normal, np.float64) / np.linalg.norm(normal)
    v = np.asarray(view, np.float64) / np.linalg.norm(view)
    NoV = float(np.clip(n @ v, 0.0, 1.0))
    t1 = table_lookup(t1_table, roughness, NoV)
    t2 = table_lookup(t2_table, roughness, NoV)
    local = (np.asarray(vertices, np.float64) - position) @ frame(n, v).T
    ff = polygon_form_factor(local @ inverse_matrix(t1).T)
    return ff * (np.asarray(f0, np.float64) * t2[0] + (f90 - np.asarray(f0, np.float64)) * t2[1])
