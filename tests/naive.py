"""Slow, obviously correct numpy references for envbake's kernels.

Each function follows SPEC.md's definitions literally, texel by texel or as one big
matrix product; the kernels are tested against them on small inputs.
"""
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


def prefilter_brute_force(kind, pixels, out_dirs, alpha, chunk=256):
    """SPEC.md's definition summed over every source texel, for each direction r of out_dirs:
    sum L D(h) (r.l)+ omega / sum D(h) (r.l)+ omega, h = normalize(r + l)."""
    d, omega, L = source_texels(kind, pixels)
    r = out_dirs.reshape(-1, 3)
    out = np.empty((r.shape[0], 3))
    for s in range(0, r.shape[0], chunk):
        cos = r[s:s + chunk] @ d.T                       # r . l
        NoH = np.sqrt(np.clip((1 + cos) / 2, 0, 1))     # r . normalize(r + l)
        w = ggx_d(NoH, alpha) * np.maximum(cos, 0) * omega
        out[s:s + chunk] = (w @ L) / w.sum(1, keepdims=True)
    return out.reshape(out_dirs.shape)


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
