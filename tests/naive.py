"""Slow, obviously correct numpy references for envbake's kernels.

Each function follows SPEC.md's definitions literally, texel by texel or as one big
matrix product; the kernels are tested against them on small inputs.
"""
import math

import numpy as np


# ------------------------------------------------------------------ geometry, straight from SPEC.md

def spec_face_direction(face, sc, tc):
    """The SPEC.md table, written out case by case (not through FACE_BASIS)."""
    one = np.ones_like(sc)
    table = {
        0: (one, -tc, -sc), 1: (-one, -tc, sc),
        2: (sc, one, tc), 3: (sc, -one, -tc),
        4: (sc, -tc, one), 5: (-sc, -tc, -one),
    }
    d = np.stack(table[face], -1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def spec_cube_directions(n):
    c = 2 * (np.arange(n) + 0.5) / n - 1
    sc, tc = np.meshgrid(c, c)      # sc varies along columns (i), tc along rows (j)
    return np.stack([spec_face_direction(f, sc, tc) for f in range(6)])


def numeric_cube_solid_angles(n, sub=16):
    """Solid angle of each face texel by midpoint integration of dA / r^3 on the face."""
    edges = 2 * np.arange(n * sub + 1) / (n * sub) - 1
    mid = 0.5 * (edges[1:] + edges[:-1])
    s, t = np.meshgrid(mid, mid)
    dA = (2 / (n * sub)) ** 2
    w = dA / (1 + s * s + t * t) ** 1.5
    return w.reshape(n, sub, n, sub).sum(axis=(1, 3))


def sample_latlong_nearest(img, d):
    h, w = img.shape[:2]
    u = 0.5 * (1 + np.arctan2(d[..., 0], -d[..., 2]) / np.pi)
    v = np.arccos(np.clip(d[..., 1], -1, 1)) / np.pi
    c = np.clip((u * w).astype(int), 0, w - 1)
    r = np.clip((v * h).astype(int), 0, h - 1)
    return img[r, c]


def sample_latlong_bilinear(img, d):
    """Bilinear lookup of a latlong at directions d (..., 3): texel centres at (c + .5)/W,
    wrapping in u, clamped to the first and last rows in v."""
    h, w = img.shape[:2]
    u = 0.5 * (1 + np.arctan2(d[..., 0], -d[..., 2]) / np.pi)
    v = np.arccos(np.clip(d[..., 1], -1, 1)) / np.pi
    fx = u * w - 0.5
    fy = np.clip(v * h - 0.5, 0, h - 1)
    x0 = np.floor(fx)
    ax = (fx - x0)[..., None]
    x0 = x0.astype(int) % w
    x1 = (x0 + 1) % w
    y0 = np.minimum(np.floor(fy).astype(int), h - 2)
    ay = (fy - y0)[..., None]
    return (img[y0, x0] * (1 - ax) * (1 - ay) + img[y0, x1] * ax * (1 - ay)
            + img[y0 + 1, x0] * (1 - ax) * ay + img[y0 + 1, x1] * ax * ay)


def latlong_reading(img, n):
    """SPEC.md's level-0 reading of a latlong for an n cube: its texels as boxes where it has
    at least as many as the cube (6 n^2), else its bilinear interpolant."""
    return "box" if img.shape[0] * img.shape[1] >= 6 * n * n else "bilinear"


def area_average(img, n, index, sub=None, reading=None, chunk=256):
    """SPEC.md's level 0 at flat texel indices `index` of an n x n cube (SPEC's face table):
    the latlong's radiance integrated over each texel's solid angle, divided by it, as
    sub x sub sub-samples uniform on the face weighted by d(omega)/d(area) =
    1/(1 + s^2 + t^2)^(3/2), each reading the texel it falls in ('box', 64 a side by default)
    or the bilinear interpolant ('bilinear', 8); `reading` by latlong_reading unless given.
    Returns (mean radiance (K, 3), the sub-samples' luminance min and max (K,), for telling
    smooth texels)."""
    reading = reading or latlong_reading(img, n)
    sub = sub or (64 if reading == "box" else 8)
    sample = sample_latlong_nearest if reading == "box" else sample_latlong_bilinear
    index = np.asarray(index)
    mean, lo, hi = np.empty((len(index), 3)), np.empty(len(index)), np.empty(len(index))
    off = (np.arange(sub) + 0.5) / sub
    for start in range(0, len(index), chunk):
        part = slice(start, start + chunk)
        face, rest = np.divmod(index[part], n * n)
        row, col = np.divmod(rest, n)
        s = 2 * (col[:, None, None] + off[None, None, :]) / n - 1          # (K, 1, sub) along i
        t = 2 * (row[:, None, None] + off[None, :, None]) / n - 1          # (K, sub, 1) along j
        s, t = np.broadcast_arrays(s, t)
        d = np.empty(s.shape + (3,))
        for f in range(6):
            m = face == f
            d[m] = spec_face_direction(f, s[m], t[m])
        weight = 1 / (1 + s * s + t * t) ** 1.5
        values = sample(img, d)
        mean[part] = (values * weight[..., None]).sum((1, 2)) / weight.sum((1, 2))[:, None]
        lum = values @ np.array([0.2126, 0.7152, 0.0722])
        lo[part], hi[part] = lum.min((1, 2)), lum.max((1, 2))
    return mean, lo, hi


def rect_solid_angle(x0, y0, x1, y1):
    """Solid angle of the face rectangle [x0, x1] x [y0, y1] at distance 1, as two spherical
    triangles (Van Oosterom & Strackee 1983: tan(omega/2) = |a.(b x c)| / (1 + a.b + b.c + c.a)
    for unit vectors a, b, c)."""
    corners = [np.stack(np.broadcast_arrays(x, y, np.ones_like(x * y)), -1)
               for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    a, b, c, d = (v / np.linalg.norm(v, axis=-1, keepdims=True) for v in corners)

    def triangle(a, b, c):
        num = np.abs(np.einsum("...k,...k->...", a, np.cross(b, c)))
        den = 1 + np.einsum("...k,...k->...", a, b) + np.einsum("...k,...k->...", b, c) \
            + np.einsum("...k,...k->...", c, a)
        return 2 * np.arctan2(num, den)
    return triangle(a, b, c) + triangle(a, c, d)


def cube_box_means(faces, n):
    """A 'gl' cube (6, m, m, 3) with m = 2^k n reduced to n: each texel the mean of its
    2^k x 2^k texels weighted by their solid angles (rect_solid_angle)."""
    m = faces.shape[1]
    k = m // n
    edges = 2 * np.arange(m + 1) / m - 1
    omega = rect_solid_angle(edges[None, :-1], edges[:-1, None], edges[None, 1:], edges[1:, None])
    weighted = (faces * omega[None, :, :, None]).reshape(6, n, k, n, k, 3).sum((2, 4))
    return weighted / omega.reshape(n, k, n, k).sum((1, 3))[None, :, :, None]


def level0_error_picture(path, img, level0):
    """Write a PNG of level 0's face -Z beside its relative error to area_average (white: 2%
    or more), where a grid of splatted points shows as lines."""
    from envbake.io.images import write_image
    n = level0.shape[1]
    w = np.array([0.2126, 0.7152, 0.0722])
    lum = level0[5].astype(np.float64) @ w
    ref = area_average(img, n, np.arange(5 * n * n, 6 * n * n), sub=8)[0] @ w
    rel = np.clip(np.abs(lum.reshape(-1) - ref) / np.maximum(ref, 1e-6) / 0.02, 0, 1).reshape(n, n)
    shown = np.clip(lum / max(np.percentile(lum, 99), 1e-30), 0, 1) ** (1 / 2.2)
    picture = np.concatenate([shown, rel], axis=1)
    write_image(path, np.repeat(picture[..., None], 3, axis=2).astype(np.float32), "uint8")
    return path


# ------------------------------------------------------------------ spherical harmonics

def spec_sh3(d):
    """The nine SPEC.md basis functions, constants as printed there."""
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([
        0.282095 * np.ones_like(x),
        0.488603 * y, 0.488603 * z, 0.488603 * x,
        1.092548 * x * y, 1.092548 * y * z, 0.315392 * (3 * z * z - 1),
        1.092548 * x * z, 0.546274 * (x * x - y * y)], -1)


def latlong_texels(img):
    """(directions (N, 3), solid angles (N,), radiance (N, 3)) of every latlong texel."""
    from envbake.sphere.geometry import latlong_directions, latlong_solid_angles
    h, w = img.shape[:2]
    d = latlong_directions(w, h).reshape(-1, 3)
    omega = np.repeat(latlong_solid_angles(w, h), w)
    return d, omega, img.reshape(-1, 3).astype(np.float64)


def sh_project(img, basis):
    """L_k = sum_texels L Y_k omega, as one matrix product."""
    d, omega, L = latlong_texels(img)
    return basis(d).T @ (L * omega[:, None])


def clamped_cosine_irradiance(img, normals):
    """E/pi = (1/pi) sum_texels L max(0, n.w) omega, brute force."""
    d, omega, L = latlong_texels(img)
    cos = np.maximum(normals.reshape(-1, 3) @ d.T, 0)
    return (cos @ (L * omega[:, None]) / np.pi).reshape(normals.shape)


# ------------------------------------------------------------------ split-sum LUT

def split_sum_lut(size, n_theta=256, n_phi=128):
    """(scale, bias) per texel centre by a midpoint grid over the classic GGX warp
    h ~ D(h)(n.h) (another sampler and warp than the kernel's), with the SPEC's terms written
    out: GGX D, height-correlated Smith G2, Schlick Fresnel. Symmetric in phi, so phi in [0, pi]."""
    # u1 = 1 - (1 - s)^3 crowds the grid towards grazing h, where grazing views have their
    # sharp features
    s = (np.arange(n_theta) + 0.5) / n_theta
    u2 = (np.arange(n_phi) + 0.5) / n_phi * 0.5
    s, u2 = [a.ravel() for a in np.meshgrid(s, u2, indexing="ij")]
    u1 = 1 - (1 - s) ** 3
    jac = 3 * (1 - s) ** 2
    out = np.zeros((size, size, 2))
    for r in range(size):
        alpha = ((r + 0.5) / size) ** 2
        a2 = alpha * alpha
        cos_h = np.sqrt((1 - u1) / (1 + (a2 - 1) * u1))
        sin_h = np.sqrt(1 - cos_h ** 2)
        phi = 2 * np.pi * u2
        h = np.stack([sin_h * np.cos(phi), sin_h * np.sin(phi), cos_h], -1)
        NoV = (np.arange(size) + 0.5) / size
        v = np.stack([np.sqrt(1 - NoV ** 2), np.zeros(size), NoV], -1)
        VoH = v @ h.T                                        # (size, samples)
        NoH = h[:, 2][None, :]
        NoL = 2 * VoH * NoH - NoV[:, None]
        ok = (NoL > 0) & (VoH > 0)
        NoLc = np.where(ok, NoL, 1.0)
        NoVb = NoV[:, None]
        lam_v = np.sqrt(NoVb ** 2 * (1 - a2) + a2)
        lam_l = np.sqrt(NoLc ** 2 * (1 - a2) + a2)
        vis = 0.5 / (NoLc * lam_v + NoVb * lam_l)
        # f cos / pdf(l), pdf(l) = D NoH / (4 VoH)
        g_vis = np.where(ok, vis * 4 * NoLc * VoH / NoH, 0.0)
        fc = (1 - VoH) ** 5
        out[r, :, 0] = ((1 - fc) * g_vis * jac).mean(1)
        out[r, :, 1] = (fc * g_vis * jac).mean(1)
    return out


# ------------------------------------------------------------------ specular prefilter

def ggx_d(NoH, alpha):
    a2 = alpha * alpha
    f = NoH * NoH * (a2 - 1) + 1
    return a2 / (np.pi * f * f)


def source_texels(kind, pixels):
    """(directions, solid angles, radiance) of every texel of a latlong or cube environment."""
    from envbake.sphere.geometry import cube_directions, cube_solid_angles
    if kind == "latlong":
        return latlong_texels(pixels)
    n = pixels.shape[1]
    d = cube_directions(n).reshape(-1, 3)
    omega = np.broadcast_to(cube_solid_angles(n), (6, n, n)).reshape(-1)
    return d, omega, pixels.reshape(-1, 3).astype(np.float64)


def lobe_brute_force(kind, pixels, out_dirs, lobe, chunk=256):
    """sum L lobe(r.l) omega / sum lobe(r.l) omega over every source texel, for each direction
    r of out_dirs; lobe maps the cosines r.l to weights."""
    d, omega, L = source_texels(kind, pixels)
    r = out_dirs.reshape(-1, 3)
    out = np.empty((r.shape[0], 3))
    for s in range(0, r.shape[0], chunk):
        w = lobe(r[s:s + chunk] @ d.T) * omega
        out[s:s + chunk] = (w @ L) / w.sum(1, keepdims=True)
    return out.reshape(out_dirs.shape)


def prefilter_brute_force(kind, pixels, out_dirs, alpha, chunk=256):
    """SPEC.md's definition summed over every source texel, for each direction r of out_dirs:
    sum L D(h) (r.l)+ omega / sum D(h) (r.l)+ omega, h = normalize(r + l)."""
    def ggx(cos):                                        # cos = r . l
        NoH = np.sqrt(np.clip((1 + cos) / 2, 0, 1))     # r . normalize(r + l)
        return ggx_d(NoH, alpha) * np.maximum(cos, 0)
    return lobe_brute_force(kind, pixels, out_dirs, ggx, chunk)


def phong_brute_force(kind, pixels, out_dirs, exponent, chunk=256):
    """SPEC.md's Phong level summed over every source texel: sum L (r.l)+^n omega /
    sum (r.l)+^n omega, for each direction r of out_dirs."""
    return lobe_brute_force(kind, pixels, out_dirs, lambda cos: np.maximum(cos, 0) ** exponent,
                            chunk)


def ggx_specular_brute_force(kind, pixels, normals, views, roughness, chunk=32):
    """The specular of a GGX surface with F = 1, summed over every source texel, for each
    (n, v): sum L(l) D(h) G2(v, l) / (4 n.v) omega over n.l > 0, with the height-correlated
    G2 = 1 / (1 + Lambda(v) + Lambda(l)) and n.h = (n.v + n.l) / |v + l|."""
    d, omega, L = source_texels(kind, pixels)
    n = normals.reshape(-1, 3)
    v = views.reshape(-1, 3)
    r = np.broadcast_to(np.asarray(roughness, np.float64), normals.shape[:-1]).ravel()
    out = np.empty((n.shape[0], 3))
    for s in range(0, n.shape[0], chunk):
        ns, vs, a = n[s:s + chunk], v[s:s + chunk], (r[s:s + chunk] ** 2)[:, None]
        NoL = ns @ d.T
        VoL = vs @ d.T
        NoV = np.sum(ns * vs, axis=1)[:, None]
        NoH = (NoV + NoL) / np.sqrt(np.maximum(2 + 2 * VoL, 1e-12))
        g2 = 1 / (1 + smith_lambda(NoV, a) + smith_lambda(NoL, a))
        f = np.where(NoL > 0, ggx_d(np.clip(NoH, 0, 1), a) * g2 / (4 * NoV), 0)
        out[s:s + chunk] = (f * omega) @ L
    return out.reshape(normals.shape)


def charlie_dfg(size, n_theta=2048, n_phi=256):
    """The sheen term per texel centre: integral of D_charlie(h) V_neubelt NoL dl, written in
    h: 4 VoH dh, on a midpoint grid over the hemisphere of h (phi in [0, pi], doubled)."""
    t = (np.arange(n_theta) + 0.5) / n_theta * (np.pi / 2)
    p = (np.arange(n_phi) + 0.5) / n_phi * np.pi
    T, P = np.meshgrid(t, p, indexing="ij")
    h = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    dh = (np.sin(T) * (np.pi / 2 / n_theta) * (np.pi / n_phi)).reshape(-1) * 2
    out = np.zeros((size, size))
    for r in range(size):
        alpha = ((r + 0.5) / size) ** 2
        sin_h = np.sqrt(np.maximum(1 - h[:, 2] ** 2, 0))
        D = (2 + 1 / alpha) * sin_h ** (1 / alpha) / (2 * np.pi)
        for c in range(size):
            NoV = (c + 0.5) / size
            v = np.array([np.sqrt(1 - NoV ** 2), 0, NoV])
            VoH = h @ v
            NoL = 2 * VoH * h[:, 2] - NoV
            ok = (NoL > 0) & (VoH > 0)
            V = 1 / (4 * (NoL + NoV - NoL * NoV))
            out[r, c] = np.sum(np.where(ok, D * V * NoL * 4 * VoH * dh, 0))
    return out


# ------------------------------------------------------------------ polygonal lights

def ray_hits_polygon(dirs, vertices):
    """Which unit directions (M, 3) from the origin pass through a convex planar polygon."""
    v = np.asarray(vertices, np.float64)
    nl = np.cross(v[1] - v[0], v[2] - v[0])
    denom = dirs @ nl
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (v[0] @ nl) / denom
    hit = (t > 0) & np.isfinite(t)
    x = dirs * np.where(hit, t, 0)[:, None]
    sign = None
    for i in range(len(v)):
        a, b = v[i], v[(i + 1) % len(v)]
        s = np.cross(b - a, x - a) @ nl
        sign = s >= 0 if sign is None else sign
        hit &= (s >= 0) == sign if i == 0 else (s >= 0) == (np.cross(v[1] - v[0], x - v[0]) @ nl >= 0)
    return hit


def _vndf(v, u1, u2, alpha):
    """Heitz 2018's visible-normal warp, written out in numpy (v in the +z frame)."""
    vh = np.array([alpha * v[0], alpha * v[1], v[2]])
    vh /= np.linalg.norm(vh)
    lensq = vh[0] ** 2 + vh[1] ** 2
    t1 = np.array([-vh[1], vh[0], 0.0]) / np.sqrt(lensq) if lensq > 0 else np.array([1.0, 0, 0])
    t2 = np.cross(vh, t1)
    r = np.sqrt(u1)
    phi = 2 * np.pi * u2
    p1, p2 = r * np.cos(phi), r * np.sin(phi)
    s = 0.5 * (1 + vh[2])
    p2 = (1 - s) * np.sqrt(np.maximum(0, 1 - p1 * p1)) + s * p2
    p3 = np.sqrt(np.maximum(0, 1 - p1 * p1 - p2 * p2))
    nh = p1[:, None] * t1 + p2[:, None] * t2 + p3[:, None] * vh
    ne = np.stack([alpha * nh[:, 0], alpha * nh[:, 1], np.maximum(0, nh[:, 2])], -1)
    return ne / np.linalg.norm(ne, axis=1, keepdims=True)


def smith_lambda(mu, alpha):
    mu = np.clip(mu, 1e-12, 1)
    return 0.5 * (-1 + np.sqrt(1 + alpha * alpha * (1 - mu * mu) / (mu * mu)))


def polygon_ggx(normal, view, alpha, vertices, grid=1024, f0=None, chunk=1 << 18):
    """The integral of f(v, l) (n.l) over the polygon's solid angle (GGX, height-correlated
    Smith, F = 1 or Schlick with f0), by quadrature of the visible-normal warp on a
    grid x grid midpoint lattice: f (n.l) / pdf = G2 / G1, times 'l passes through it'."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    v = np.asarray(view, float) / np.linalg.norm(view)
    t1 = v - n * (v @ n)
    t1 = t1 / np.linalg.norm(t1) if np.linalg.norm(t1) > 1e-12 else np.cross(n, [1.0, 0, 0] if abs(n[0]) < .9 else [0, 1.0, 0])
    t1 /= np.linalg.norm(t1)
    basis = np.stack([t1, np.cross(n, t1), n])
    vl = basis @ v
    local = (np.asarray(vertices, float)) @ basis.T
    u = (np.arange(grid) + 0.5) / grid
    U1, U2 = [a.ravel() for a in np.meshgrid(u, u)]
    total = 0.0
    lam_v = smith_lambda(vl[2], alpha)
    for s in range(0, U1.size, chunk):
        h = _vndf(vl, U1[s:s + chunk], U2[s:s + chunk], alpha)
        voh = h @ vl
        l = 2 * voh[:, None] * h - vl
        ok = (l[:, 2] > 0) & (voh > 0)
        w = np.where(ok, (1 + lam_v) / (1 + lam_v + smith_lambda(l[:, 2], alpha)), 0.0)
        if f0 is not None:
            w = w * (f0 + (1 - f0) * (1 - np.clip(voh, 0, 1)) ** 5)
        total += (w * ray_hits_polygon(l, local)).sum()
    return total / U1.size


def _clip_planar(poly, axis):
    """A planar convex polygon (K, 3) cut by the plane axis.x = 0, keeping axis.x >= 0."""
    out = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        dp, dq = p @ axis, q @ axis
        if dp >= 0:
            out.append(p)
        if (dp >= 0) != (dq >= 0):
            out.append(p + dp / (dp - dq) * (q - p))
    return np.array(out).reshape(-1, 3)


def polygon_lambert(normal, vertices, order=48, levels=3):
    """(1/pi) * integral of max(0, n.l) over the polygon's solid angle, by Gauss-Legendre
    quadrature over its area (dw = cos_l dA / r^2), the polygon first clipped geometrically
    to the half-space n.x >= 0 and cut into triangles, each split `levels` times."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    pts = np.asarray(vertices, float)
    pts = _clip_planar(pts, n)              # geometric clipping to n.x >= 0
    if len(pts) < 3:
        return 0.0
    nl = np.cross(pts[1] - pts[0], pts[2] - pts[0])
    nl /= np.linalg.norm(nl)
    x, w = np.polynomial.legendre.leggauss(order)
    x, w = 0.5 * (x + 1), 0.5 * w
    total = 0.0
    tris = [(pts[0], pts[i], pts[i + 1]) for i in range(1, len(pts) - 1)]
    for _ in range(levels):
        tris = [t for a, b, c in tris for t in
                ((a, (a + b) / 2, (a + c) / 2), ((a + b) / 2, b, (b + c) / 2),
                 ((a + c) / 2, (b + c) / 2, c), ((a + b) / 2, (b + c) / 2, (a + c) / 2))]
    S, T = np.meshgrid(x, x, indexing="ij")
    W = np.outer(w, w)
    for a, b, c in tris:
        # Duffy map of the unit square onto the triangle: p = a + s (b - a) + s t (c - b)
        p = a + S[..., None] * (b - a) + (S * T)[..., None] * (c - b)
        jac = S * np.linalg.norm(np.cross(b - a, c - b))
        r2 = (p * p).sum(-1)
        integrand = np.maximum(p @ n, 0) * np.abs(p @ nl) / (np.pi * r2 * r2)
        total += (integrand * jac * W).sum()
    return total


# ------------------------------------------------------------------ Phong over polygons

_GL = {16: np.polynomial.legendre.leggauss(16)}


def _triangle_rule(p0, p1, p2, f, order):
    """Gauss-Legendre on the square mapped onto the triangle (Duffy): sum of f dA."""
    x, w = _GL[order]
    x, w = (x + 1) / 2, w / 2
    s, t = np.meshgrid(x, x, indexing="ij")
    ws = np.outer(w, w) * s
    pts = p0 + s[..., None] * (p1 - p0) + (s * t)[..., None] * (p2 - p1)
    area2 = np.linalg.norm(np.cross(p1 - p0, p2 - p1))
    return float((f(pts) * ws).sum() * area2)


def _split(p0, p1, p2):
    a, b, c = (p0 + p1) / 2, (p1 + p2) / 2, (p2 + p0) / 2
    return (p0, a, c), (a, p1, b), (c, b, p2), (a, b, c)


def _adaptive(p0, p1, p2, f, tol, whole=None, depth=0):
    """The triangle's integral: its 16^2 rule against the sum of its four halves' (each at
    least 3 levels down, so a narrow peak is not missed), split further until they agree."""
    whole = _triangle_rule(p0, p1, p2, f, 16) if whole is None else whole
    parts = [_triangle_rule(*t, f, 16) for t in _split(p0, p1, p2)]
    if depth >= 3 and abs(sum(parts) - whole) <= tol or depth >= 14:
        return sum(parts)
    return sum(_adaptive(*t, f, tol / 4, part, depth + 1)
               for t, part in zip(_split(p0, p1, p2), parts))


def phong_cubature(vertices, axis, exponent, normal=None, tol=1e-13):
    """integral over the spherical projection (seen from the origin) of a planar convex
    polygon of max(0, a.l)^n, times max(0, b.l) with a normal: the polygon cut in its own plane
    by a.x >= 0 (and b.x >= 0), fanned into triangles, each integrated over the plane with the
    solid-angle Jacobian |N.x| / |x|^3 by a Gauss-Legendre rule of 16^2 points, split in four
    (at least three times) until a triangle and its halves agree to `tol`."""
    poly = np.asarray(vertices, np.float64)
    a = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    b = None if normal is None else np.asarray(normal, np.float64) / np.linalg.norm(normal)
    poly = _clip_planar(poly, a)
    if b is not None and len(poly) >= 3:
        poly = _clip_planar(poly, b)
    if len(poly) < 3:
        return 0.0
    plane = np.cross(poly[1] - poly[0], poly[2] - poly[0])
    plane /= np.linalg.norm(plane)

    def f(x):
        r = np.linalg.norm(x, axis=-1)
        l = x / r[..., None]
        value = np.maximum(l @ a, 0) ** exponent
        if b is not None:
            value = value * np.maximum(l @ b, 0)
        return value * np.abs(x @ plane) / r ** 3
    return sum(_adaptive(poly[0], poly[i], poly[i + 1], f, tol) for i in range(1, len(poly) - 1))


# ------------------------------------------------------------------ shaped and textured lights

def _ggx_directions(normal, view, alpha, grid, chunk=1 << 18):
    """Yield (directions (M, 3) in world space, weights f (n.l) / pdf / grid^2) of the visible-
    normal warp on a grid x grid midpoint lattice (F = 1), as polygon_ggx draws them."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    v = np.asarray(view, float) / np.linalg.norm(view)
    t1 = v - n * (v @ n)
    if np.linalg.norm(t1) < 1e-12:
        t1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < .9 else [0, 1.0, 0])
    t1 /= np.linalg.norm(t1)
    basis = np.stack([t1, np.cross(n, t1), n])
    vl = basis @ v
    u = (np.arange(grid) + 0.5) / grid
    U1, U2 = [a.ravel() for a in np.meshgrid(u, u)]
    lam_v = smith_lambda(vl[2], alpha)
    for s in range(0, U1.size, chunk):
        h = _vndf(vl, U1[s:s + chunk], U2[s:s + chunk], alpha)
        voh = h @ vl
        l = 2 * voh[:, None] * h - vl
        ok = (l[:, 2] > 0) & (voh > 0)
        w = np.where(ok, (1 + lam_v) / (1 + lam_v + smith_lambda(l[:, 2], alpha)), 0.0)
        yield l @ basis, w / U1.size


def ray_hits_ellipse(dirs, centre, u, v):
    """Which unit directions from the origin pass through the ellipse centre + x u + y v,
    x^2 + y^2 <= 1."""
    nl = np.cross(u, v)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (centre @ nl) / (dirs @ nl)
    hit = (t > 0) & np.isfinite(t)
    p = dirs * np.where(hit, t, 0)[:, None] - centre
    gram = np.array([[u @ u, u @ v], [u @ v, v @ v]])
    xy = np.linalg.solve(gram, np.stack([p @ u, p @ v]))
    return hit & (xy[0] ** 2 + xy[1] ** 2 <= 1)


def ray_hits_sphere(dirs, centre, radius):
    """Which unit directions from the origin (outside the sphere) meet the sphere."""
    b = dirs @ centre
    return (b > 0) & (b * b - (centre @ centre - radius * radius) >= 0)


def ray_hits_tube_side(dirs, p0, p1, radius):
    """Which unit directions from the origin first meet the side of the solid cylinder of
    `radius` around p0 -> p1 (its flat ends are closed and dark: a ray that meets an end
    first does not count)."""
    axis = p1 - p0
    length = np.linalg.norm(axis)
    w = axis / length
    # side: |(o + t d - p0) x w| = radius, with o = 0
    dp = dirs - np.outer(dirs @ w, w)
    q = -p0 - (-p0 @ w) * w
    a = (dp * dp).sum(1)
    b = 2 * (dp @ q)
    c = q @ q - radius * radius
    disc = b * b - 4 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t_side = (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a)
    side = (disc >= 0) & (t_side > 0)
    s = (t_side[:, None] * dirs - p0) @ w
    side &= (s >= 0) & (s <= length)
    if c < 0:                      # the eye is inside the infinite cylinder: only ends visible
        side[:] = False
    return side


def shape_ggx(normal, view, alpha, hits, grid=1024, f0=None):
    """The integral of f(v, l) (n.l) over the directions `hits(dirs)` accepts (GGX, height-
    correlated Smith, F = 1), by quadrature of the visible-normal warp (as polygon_ggx)."""
    total = 0.0
    for dirs, w in _ggx_directions(normal, view, alpha, grid):
        total += (w * hits(dirs)).sum()
    return total


def disk_lambert(normal, centre, u, v, order=96):
    """(1/pi) integral of max(0, n.l) over the ellipse centre + x u + y v (x^2 + y^2 <= 1) seen
    from the origin, by Gauss-Legendre quadrature over its area (dw = cos dA / r^2), on the
    part of it with n.x >= 0 (cut geometrically, so the integrand is smooth)."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    c, u, v = (np.asarray(a, float) for a in (centre, u, v))
    # the half-plane a + b x + e y >= 0 of the unit disk; rotate it to x' >= x0
    a, b, e = c @ n, u @ n, v @ n
    g = math.hypot(b, e)
    if g < 1e-300:
        if a <= 0:
            return 0.0
        b, e, x0 = 1.0, 0.0, -1.0
    else:
        b, e, x0 = b / g, e / g, -a / g
    if x0 >= 1:
        return 0.0
    x0 = max(x0, -1.0)
    # x' = cos(theta), theta in [0, acos x0]; y' = sin(theta) t, t in [-1, 1]
    xg, wg = np.polynomial.legendre.leggauss(order)
    top = math.acos(x0)
    theta = 0.5 * top * (xg + 1)
    wt = 0.5 * top * wg
    T, S = np.meshgrid(theta, xg, indexing="ij")
    W = np.outer(wt, wg) * np.sin(T) ** 2          # dx' dy' = sin(theta) dtheta sin(theta) dt
    xp, yp = np.cos(T), np.sin(T) * S
    x, y = b * xp - e * yp, e * xp + b * yp
    P = c + x[..., None] * u + y[..., None] * v
    nl = np.cross(u, v)
    jac = np.linalg.norm(nl)
    nl /= jac
    r2 = (P * P).sum(-1)
    integrand = np.maximum(P @ n, 0) * np.abs(P @ nl) / (math.pi * r2 * r2)
    return float((integrand * W).sum() * jac)


def sphere_lambert_snyder(normal, centre, radius):
    """The form factor of a sphere seen from the origin, clipped to the horizon of `normal`:
    Snyder's closed form for a spherical cap of half-angle s whose axis is w from the normal
    ("Area light sources for real-time graphics", 1996), written out on its own here."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    c = np.asarray(centre, float)
    d = np.linalg.norm(c)
    if d <= radius:
        return 1.0
    s = math.asin(radius / d)
    w = math.acos(np.clip(c @ n / d, -1, 1))
    if w <= math.pi / 2 - s:
        return math.cos(w) * math.sin(s) ** 2
    if w >= math.pi / 2 + s:
        return 0.0
    g = math.asin(np.clip(math.cos(s) / math.sin(w), -1, 1))
    G = -2 * math.sin(w) * math.cos(s) * math.cos(g) + math.pi / 2 - g + math.sin(g) * math.cos(g)
    H = math.cos(w) * (math.cos(g) * math.sqrt(max(math.sin(s) ** 2 - math.cos(g) ** 2, 0))
                       + math.sin(s) ** 2 * math.asin(np.clip(math.cos(g) / math.sin(s), -1, 1)))
    if w < math.pi / 2:
        return (math.pi * math.cos(w) * math.sin(s) ** 2 + G - H) / math.pi
    return (G + H) / math.pi


def light_texture_level(light, k, order=8):
    """Level k >= 1 of a light texture's chain by its definition, texel by texel: at each
    level-k texel centre x, the sum over blocks of max(1, 2^(k-3)) level-0 texels of (the
    block's mean light, its covered fraction) times the block's form factor seen from 2^k
    texels above x, the form factor by Gauss-Legendre quadrature of h^2 / (pi (h^2 +
    rho^2)^2) over the block (order^2 points; the kernel is smooth at the block's scale)."""
    light = np.asarray(light, float)
    height, width = light.shape[:2]
    block = 1 << max(0, k - 3)
    h = float(1 << k)
    nby, nbx = -(-height // block), -(-width // block)
    means = np.zeros((nby, nbx, 4))
    for i in range(nby):
        for j in range(nbx):
            part = light[i * block:(i + 1) * block, j * block:(j + 1) * block]
            means[i, j, :3] = part.sum((0, 1)) / block ** 2
            means[i, j, 3] = part.shape[0] * part.shape[1] / block ** 2
    g, gw = np.polynomial.legendre.leggauss(order)
    g, gw = (g + 1) / 2 * block, gw / 2 * block
    hk, wk = max(1, height >> k), max(1, width >> k)
    out = np.zeros((hk, wk, 4))
    by, bx = np.arange(nby) * block, np.arange(nbx) * block
    for r in range(hk):
        for c in range(wk):
            yc, xc = (r + 0.5) * height / hk, (c + 0.5) * width / wk
            dy = by[:, None] + g[None, :] - yc                       # (nby, order)
            dx = bx[:, None] + g[None, :] - xc
            rho2 = dy[:, None, :, None] ** 2 + dx[None, :, None, :] ** 2
            weight = (h * h / (math.pi * (h * h + rho2) ** 2) * gw[None, None, :, None]
                      * gw[None, None, None, :]).sum((2, 3))
            out[r, c] = (weight[..., None] * means).sum((0, 1))
    return out


def bilinear_texture(texture, u, v):
    """The texture (h, w, C) at (u, v) (arrays) as a GPU's bilinear filter reads it: texel
    centres at (i + .5)/w, clamp to edge."""
    h, w = texture.shape[:2]
    fx = np.clip(u, 0, 1) * w - 0.5
    fy = np.clip(v, 0, 1) * h - 0.5
    x0, y0 = np.floor(fx).astype(int), np.floor(fy).astype(int)
    ax, ay = (fx - x0)[:, None], (fy - y0)[:, None]

    def at(x, y):
        return texture[np.clip(y, 0, h - 1), np.clip(x, 0, w - 1)]
    return ((at(x0, y0) * (1 - ax) + at(x0 + 1, y0) * ax) * (1 - ay)
            + (at(x0, y0 + 1) * (1 - ax) + at(x0 + 1, y0 + 1) * ax) * ay)


def _parallelogram_uv(points, quad):
    """(u, v) of points on the plane of the parallelogram quad: p = q0 + u (q1 - q0) + v (q3 - q0)."""
    e1, e2 = quad[1] - quad[0], quad[3] - quad[0]
    gram = np.array([[e1 @ e1, e1 @ e2], [e1 @ e2, e2 @ e2]])
    x = points - quad[0]
    return np.linalg.solve(gram, np.stack([x @ e1, x @ e2]))


def textured_quad_ggx(normal, view, alpha, quad, texture, grid=512):
    """RGB: the integral of f(v, l) (n.l) L(l) over a parallelogram light whose radiance is
    its bilinear texture ((0, 0) at vertex 0, u along 0 -> 1, v along 0 -> 3), by quadrature
    of the visible-normal warp (as polygon_ggx)."""
    quad = np.asarray(quad, float)
    nl = np.cross(quad[1] - quad[0], quad[3] - quad[0])
    total = np.zeros(texture.shape[2])
    for dirs, w in _ggx_directions(normal, view, alpha, grid):
        hit = ray_hits_polygon(dirs, quad)
        d = dirs[hit]
        t = (quad[0] @ nl) / (d @ nl)
        u, v = _parallelogram_uv(d * t[:, None], quad)
        total += (w[hit][:, None] * bilinear_texture(texture, u, v)).sum(0)
    return total


def textured_quad_lambert(normal, quad, texture, sub=4):
    """RGB E/pi of a parallelogram light whose radiance is its bilinear texture, seen from the
    origin: (1/pi) sum L cos cos' / r^2 dA by the midpoint rule on sub x sub points per texel
    (the part of the light below the horizon of `normal` left out)."""
    quad = np.asarray(quad, float)
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    h, w = texture.shape[:2]
    e1, e2 = quad[1] - quad[0], quad[3] - quad[0]
    nl = np.cross(e1, e2)
    area = np.linalg.norm(nl)
    nl /= area
    u = (np.arange(w * sub) + 0.5) / (w * sub)
    v = (np.arange(h * sub) + 0.5) / (h * sub)
    U, V = [a.ravel() for a in np.meshgrid(u, v)]
    P = quad[0] + U[:, None] * e1 + V[:, None] * e2
    r2 = (P * P).sum(1)
    weight = np.maximum(P @ n, 0) * np.abs(P @ nl) / (math.pi * r2 * r2) * area / U.size
    return (weight[:, None] * bilinear_texture(texture, U, V)).sum(0)
