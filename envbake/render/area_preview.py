"""`preview --area-light`: a floor lit by an area light, shaded with the LTC tables on the
left half and by brute force on the right, with an error inset and a caption.

Scene: the floor y = 0, seen from (0, 1.5, 3) looking at (0, 0.35, -1.5); strips of perceptual
roughness running across the image, nearest first; a two-sided light of radiance
LIGHT_RADIANCE above the far end: a rectangle tilted towards the viewer, the same with the
bundled test texture (or any light texture), a disk in the same plane, a sphere or a tube
(LIGHTS). Every floor pixel is shaded as a real-time engine would (the Python API's kernels:
lighting/polygon.py, ellipse.py, line.py, textured.py):

    +--------------------------------------------------------------------------+
    |  colour = L ( albedo F_lambert  +  specular )                            |
    |  specular = F_ltc(M^-1 light) (F0 t2.x + (1 - F0) t2.y)       (left)      |
    |           = integral of f (n.l) over the light, quadrature     (right)    |
    +--------------------------------------------------------------------------+

(a textured light's form factors carry the chain's fetch; on the right the diffuse part is
brute force too where the left one is not exact: the textured quad and the tube).

The inset (top left, at a quarter of the resolution) maps |LTC - brute force| / (the pixel's
radiance) over the whole floor, black 0 to white 10%: how far the LTC moves what one sees.
Tone mapping as the IBL preview's.
"""
import math

import numpy as np
from numba import njit, prange

from ..config import NJIT, NJIT_PARALLEL
from ..errors import UsageError
from ..lighting.brdf import smith_lambda
from ..lighting.ellipse import ellipse_axes, ellipse_in, ltc_basis, positive_radius, sphere_in
from ..lighting.light_texture import check_light, light_chain
from ..lighting.line import tube_in
from ..lighting.polygon import (ggx_quad_quadrature, lambert_form_factor, ltc_terms, ray_hits_quad,
                                shading_frame)
from ..lighting.textured import (bilinear_coordinates, level_fetch, pack_chain, quad_vertices,
                                textured_terms)
from ..sphere.sampling import sample_ggx_visible_normal
from .preview import caption, tonemap

ROUGHNESS_STRIPS = (0.15, 0.3, 0.5, 0.7, 0.9)
ALBEDO = 0.2
F0 = 0.04
LIGHT_RADIANCE = 12.0
CAMERA = (0.0, 1.5, 3.0)
TARGET = (0.0, 0.35, -1.5)
FLOOR_Z = (-4.0, 2.0)                 # the floor's extent along z; strips split it
BRUTE_FORCE_GRID = 24
SHAPE_GRID = 32                       # the other lights': finer, for the tube
INSET_SCALE = 4
INSET_RANGE = 0.10


LIGHTS = ("quad", "textured", "disk", "sphere", "tube")
LIGHT_CENTRE = (0.0, 1.0, -3.2)
LIGHT_TILT = 35.0                     # degrees, towards +z
# (width, height) of each light's frame: the rectangle; a disk's diameters; a sphere of
# diameter `height`; a tube `width` long of radius height / 16
LIGHT_SIZES = {"quad": (2.4, 0.8), "textured": (2.4, 0.8), "disk": (1.2, 1.2), "sphere": (0.8, 0.8),
               "tube": (2.4, 0.8)}
PATTERN_SIZE = (96, 32)               # the bundled test texture, 3:1 as the textured quad


def light_quad(width=2.4, height=0.8, centre=LIGHT_CENTRE):
    """The rectangle: width x height centred at `centre`, tilted LIGHT_TILT degrees towards +z;
    vertex 0 -> 1 runs along -x, 0 -> 3 down the tilt."""
    t = math.radians(LIGHT_TILT)
    centre = np.asarray(centre, np.float64)
    u = np.array([width / 2, 0.0, 0.0])
    v = height / 2 * np.array([0.0, math.cos(t), math.sin(t)])
    return np.array([centre + u + v, centre - u + v, centre - u - v, centre + u - v])


def light_pattern(width=PATTERN_SIZE[0], height=PATTERN_SIZE[1]):
    """The bundled test texture (linear RGB, 0.05 .. 1): six colour bars over a grey ramp
    with a 4-texel checker, inside a white frame, so that a reflection shows which way up
    and round the light is."""
    y, x = np.mgrid[0:height, 0:width] + 0.5
    u, v = x / width, y / height
    hue = np.floor(u * 6) / 6
    bars = np.stack([np.clip(np.abs(hue * 6 - 3) - 1, 0, 1), np.clip(2 - np.abs(hue * 6 - 2), 0, 1),
                     np.clip(2 - np.abs(hue * 6 - 4), 0, 1)], -1)
    ramp = (0.1 + 0.9 * u)[..., None] * np.where(((x // 4 + y // 4) % 2)[..., None] == 0, 1.0, 0.5)
    img = np.where((v < 0.6)[..., None], bars, ramp)
    frame = (x < 1) | (x > width - 1) | (y < 1) | (y > height - 1)
    img[frame] = 1.0
    return np.clip(img, 0.05, 1.0).astype(np.float32)


class SceneLight:
    """One light of the scene: its kind's index into LIGHTS, the frame rectangle (4, 3),
    params (centre, u, v, radius: 10 numbers; a tube's ends are centre -/+ u) and the chain
    packed for the kernels (a 1 x 1 white one for untextured lights)."""

    def __init__(self, kind="quad", texture=None, scale=1.0):
        if kind not in LIGHTS:
            raise UsageError(f"--light {kind}: one of {', '.join(LIGHTS)}")
        width, height = (float(scale) * x for x in LIGHT_SIZES[kind])
        self.name = kind
        self.kind = LIGHTS.index(kind)
        quad = light_quad(width, height)
        centre = np.array(LIGHT_CENTRE)
        u, v = (quad[0] - quad[1]) / 2, (quad[0] - quad[3]) / 2      # +x, up the tilt
        # the textured quad's texture reads as an image to the viewer: (0, 0) top left
        self.quad = quad[[1, 0, 3, 2]] if kind == "textured" else quad
        radius = height / 2 if kind == "sphere" else height / 16
        self.params = np.concatenate([centre, u, v, [radius]])
        # the API's checks: a zero or flat light is the one-line error it is there
        if kind in ("quad", "textured"):
            quad_vertices(self.quad)
        elif kind == "disk":
            ellipse_axes(centre, u, v)
        else:
            positive_radius(radius, kind)
        if kind == "textured":
            self.texture = light_pattern() if texture is None else texture
            self.chain = light_chain(check_light(self.texture))
        else:
            self.texture, self.chain = None, [np.ones((1, 1, 4), np.float32)]
        self.packed = pack_chain(self.chain)

    def kernel_args(self):
        return (self.kind, self.quad, self.params) + self.packed


@njit(**NJIT)
def light_hit(kind, quad, params, texels, offsets, sizes, ox, oy, oz, dx, dy, dz):
    """(whether the ray o + t d, t > 0, meets the light's emitting surface first; its relative
    radiance there, r, g, b): the rectangle (textured: the bilinear texture, the chain's level
    0), the disk, the sphere, a tube's side (its ends are dark)."""
    if kind <= 1:
        if not ray_hits_quad(ox, oy, oz, dx, dy, dz, quad):
            return False, 0.0, 0.0, 0.0
        if kind == 0:
            return True, 1.0, 1.0, 1.0
        e1x, e1y, e1z = quad[1, 0] - quad[0, 0], quad[1, 1] - quad[0, 1], quad[1, 2] - quad[0, 2]
        e2x, e2y, e2z = quad[3, 0] - quad[0, 0], quad[3, 1] - quad[0, 1], quad[3, 2] - quad[0, 2]
        nx, ny, nz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
        t = (nx * (quad[0, 0] - ox) + ny * (quad[0, 1] - oy) + nz * (quad[0, 2] - oz)) / (
            nx * dx + ny * dy + nz * dz)
        u, v = bilinear_coordinates(quad, ox + t * dx, oy + t * dy, oz + t * dz)
        r, g, b, _ = level_fetch(texels, offsets, sizes, 0, u, v)
        return True, r, g, b
    cx, cy, cz = params[0], params[1], params[2]
    ux, uy, uz, vx, vy, vz = params[3], params[4], params[5], params[6], params[7], params[8]
    if kind == 2:
        nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        denom = nx * dx + ny * dy + nz * dz
        if denom == 0.0:
            return False, 0.0, 0.0, 0.0
        t = (nx * (cx - ox) + ny * (cy - oy) + nz * (cz - oz)) / denom
        hx, hy, hz = ox + t * dx - cx, oy + t * dy - cy, oz + t * dz - cz
        uu, uv, vv = ux * ux + uy * uy + uz * uz, ux * vx + uy * vy + uz * vz, vx * vx + vy * vy + vz * vz
        pu, pv = hx * ux + hy * uy + hz * uz, hx * vx + hy * vy + hz * vz
        det = uu * vv - uv * uv
        a, b = (vv * pu - uv * pv) / det, (uu * pv - uv * pu) / det
        hit = t > 0.0 and a * a + b * b <= 1.0
        return hit, 1.0, 1.0, 1.0
    radius = params[9]
    fx, fy, fz = cx - ox, cy - oy, cz - oz
    if kind == 3:
        b = fx * dx + fy * dy + fz * dz
        hit = b > 0.0 and b * b - (fx * fx + fy * fy + fz * fz - radius * radius) >= 0.0
        return hit, 1.0, 1.0, 1.0
    # the tube: axis centre -/+ u; its side, unless the eye is within its radius
    half = math.sqrt(ux * ux + uy * uy + uz * uz)
    wx, wy, wz = ux / half, uy / half, uz / half
    qx, qy, qz = -fx, -fy, -fz
    dw, qw = dx * wx + dy * wy + dz * wz, qx * wx + qy * wy + qz * wz
    px, py, pz = dx - dw * wx, dy - dw * wy, dz - dw * wz
    rx, ry, rz = qx - qw * wx, qy - qw * wy, qz - qw * wz
    a = px * px + py * py + pz * pz
    b = 2.0 * (px * rx + py * ry + pz * rz)
    c = rx * rx + ry * ry + rz * rz - radius * radius
    disc = b * b - 4.0 * a * c
    if a == 0.0 or disc < 0.0 or c < 0.0:
        return False, 0.0, 0.0, 0.0
    t = (-b - math.sqrt(disc)) / (2.0 * a)
    s = qw + t * dw
    return t > 0.0 and -half <= s <= half, 1.0, 1.0, 1.0


@njit(**NJIT)
def light_quadrature(n, v, p, alpha, kind, quad, params, texels, offsets, sizes, grid, f0):
    """The light's GGX specular at p (r, g, b) by quadrature of the visible-normal warp on a
    grid x grid lattice (f (n.l) / pdf = G2/G1 F), as polygon.ggx_quad_quadrature."""
    f = shading_frame(n[0], n[1], n[2], v[0], v[1], v[2])
    vx = f[0, 0] * v[0] + f[0, 1] * v[1] + f[0, 2] * v[2]
    vz = f[2, 0] * v[0] + f[2, 1] * v[1] + f[2, 2] * v[2]
    if vz <= 0.0:
        return 0.0, 0.0, 0.0
    lam_v = smith_lambda(vz, alpha)
    r = g = b = 0.0
    for j in range(grid):
        for i in range(grid):
            hx, hy, hz = sample_ggx_visible_normal(vx, 0.0, vz, (i + 0.5) / grid, (j + 0.5) / grid, alpha)
            VoH = vx * hx + vz * hz
            lx, ly, lz = 2.0 * VoH * hx - vx, 2.0 * VoH * hy, 2.0 * VoH * hz - vz
            if lz <= 0.0 or VoH <= 0.0:
                continue
            wx = f[0, 0] * lx + f[1, 0] * ly + f[2, 0] * lz
            wy = f[0, 1] * lx + f[1, 1] * ly + f[2, 1] * lz
            wz = f[0, 2] * lx + f[1, 2] * ly + f[2, 2] * lz
            hit, lr, lg, lb = light_hit(kind, quad, params, texels, offsets, sizes, p[0], p[1], p[2],
                                        wx, wy, wz)
            if hit:
                x = 1.0 - VoH
                w = (f0 + (1.0 - f0) * x * x * x * x * x) * (1.0 + lam_v) / (
                    1.0 + lam_v + smith_lambda(lz, alpha))
                r, g, b = r + w * lr, g + w * lg, b + w * lb
    scale = 1.0 / (grid * grid)
    return r * scale, g * scale, b * scale


@njit(**NJIT)
def light_area_diffuse(n, p, kind, quad, params, texels, offsets, sizes):
    """E/pi (r, g, b) of the textured quad (kind 1) or the tube (kind 4) at p by the midpoint
    rule over the light's surface, (1/pi) sum L cos cos' / r^2 dA: one point per texel of the
    texture; 64 along the tube by 32 around it (the side facing p)."""
    r = g = b = 0.0
    if kind == 1:
        h, w = sizes[0, 0], sizes[0, 1]
        for j in range(h):
            for i in range(w):
                u, v = (i + 0.5) / w, (j + 0.5) / h
                w00, w01, w11, w10 = (1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v
                dx = w00 * quad[0, 0] + w01 * quad[1, 0] + w11 * quad[2, 0] + w10 * quad[3, 0] - p[0]
                dy = w00 * quad[0, 1] + w01 * quad[1, 1] + w11 * quad[2, 1] + w10 * quad[3, 1] - p[1]
                dz = w00 * quad[0, 2] + w01 * quad[1, 2] + w11 * quad[2, 2] + w10 * quad[3, 2] - p[2]
                # the patch's area element (planar quad: du x dv is along its normal)
                e1x = (1 - v) * (quad[1, 0] - quad[0, 0]) + v * (quad[2, 0] - quad[3, 0])
                e1y = (1 - v) * (quad[1, 1] - quad[0, 1]) + v * (quad[2, 1] - quad[3, 1])
                e1z = (1 - v) * (quad[1, 2] - quad[0, 2]) + v * (quad[2, 2] - quad[3, 2])
                e2x = (1 - u) * (quad[3, 0] - quad[0, 0]) + u * (quad[2, 0] - quad[1, 0])
                e2y = (1 - u) * (quad[3, 1] - quad[0, 1]) + u * (quad[2, 1] - quad[1, 1])
                e2z = (1 - u) * (quad[3, 2] - quad[0, 2]) + u * (quad[2, 2] - quad[1, 2])
                ax, ay, az = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
                cos_n = n[0] * dx + n[1] * dy + n[2] * dz
                if cos_n <= 0.0:
                    continue
                d2 = dx * dx + dy * dy + dz * dz
                weight = cos_n * abs(ax * dx + ay * dy + az * dz) / (d2 * d2 * math.pi * w * h)
                base = offsets[0] + (j * w + i) * 4
                r, g, b = r + weight * texels[base], g + weight * texels[base + 1], b + weight * texels[base + 2]
        return r, g, b
    cx, cy, cz, radius = params[0], params[1], params[2], params[9]
    half = math.sqrt(params[3] ** 2 + params[4] ** 2 + params[5] ** 2)
    wx, wy, wz = params[3] / half, params[4] / half, params[5] / half
    # two unit vectors around the axis
    ex, ey, ez = params[6], params[7], params[8]
    le = math.sqrt(ex * ex + ey * ey + ez * ez)
    ex, ey, ez = ex / le, ey / le, ez / le
    fx, fy, fz = wy * ez - wz * ey, wz * ex - wx * ez, wx * ey - wy * ex
    along, around = 64, 32
    cell = (2.0 * half / along) * (2.0 * math.pi * radius / around)
    total = 0.0
    for j in range(around):
        phi = 2.0 * math.pi * (j + 0.5) / around
        mx, my, mz = math.cos(phi) * ex + math.sin(phi) * fx, math.cos(phi) * ey + math.sin(phi) * fy, \
            math.cos(phi) * ez + math.sin(phi) * fz
        for i in range(along):
            s = -half + 2.0 * half * (i + 0.5) / along
            dx = cx + s * wx + radius * mx - p[0]
            dy = cy + s * wy + radius * my - p[1]
            dz = cz + s * wz + radius * mz - p[2]
            facing = -(mx * dx + my * dy + mz * dz)
            cos_n = n[0] * dx + n[1] * dy + n[2] * dz
            if facing <= 0.0 or cos_n <= 0.0:
                continue
            d2 = dx * dx + dy * dy + dz * dz
            total += cos_n * facing / (d2 * d2)
    total *= cell / math.pi
    return total, total, total


@njit(**NJIT)
def light_ltc(n, v, p, roughness, t1, t2, kind, quad, params, texels, offsets, sizes, normal_frame):
    """(specular r, g, b, diffuse E/pi r, g, b) of the light (kinds 1 to 4) at p as a shader
    computes them."""
    R, magnitude, fresnel = ltc_basis(t1, t2, n, v, roughness)
    scale = F0 * magnitude + (1.0 - F0) * fresnel
    c = params[0:3]
    u = params[3:6]
    w = params[6:9]
    radius = params[9]
    if kind == 1:
        ff, r, g, b = textured_terms(R, p, quad, texels, offsets, sizes)
        fd, dr, dg, db = textured_terms(normal_frame, p, quad, texels, offsets, sizes)
        return ff * scale * r, ff * scale * g, ff * scale * b, fd * dr, fd * dg, fd * db
    if kind == 2:
        s, d = ellipse_in(R, p, c, u, w), ellipse_in(normal_frame, p, c, u, w)
    elif kind == 3:
        s, d = sphere_in(R, p, c, radius), sphere_in(normal_frame, p, c, radius)
    else:
        s, d = tube_in(R, p, c - u, c + u, radius, True), tube_in(normal_frame, p, c - u, c + u, radius, False)
    return s * scale, s * scale, s * scale, d, d, d


@njit(**NJIT_PARALLEL)
def _render(width, height, camera, forward, right, up, tan_half, strips, z_near, z_far, t1, t2, grid,
            split, kind, quad, params, texels, offsets, sizes):
    """(image (h, w, 3) linear, LTC pixel radiance (h, w), brute-force pixel radiance (h, w));
    columns x < split shade with the LTC, the others by brute force; both radiances are
    computed where split < 0 (for the inset), -1 off the floor (the mean over RGB)."""
    out = np.zeros((height, width, 3))
    pixel_ltc = np.full((height, width), -1.0)
    pixel_bf = np.full((height, width), -1.0)
    n = np.array([0.0, 1.0, 0.0])
    normal_frame = shading_frame(0.0, 1.0, 0.0, 0.0, 1.0, 0.0)
    for y in prange(height):
        for x in range(width):
            sx = (2.0 * (x + 0.5) / width - 1.0) * tan_half
            sy = (1.0 - 2.0 * (y + 0.5) / height) * tan_half * height / width
            d = forward + sx * right + sy * up
            d /= math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            hit, lr, lg, lb = light_hit(kind, quad, params, texels, offsets, sizes, camera[0],
                                        camera[1], camera[2], d[0], d[1], d[2])
            if hit:
                out[y, x, 0], out[y, x, 1], out[y, x, 2] = (LIGHT_RADIANCE * lr, LIGHT_RADIANCE * lg,
                                                            LIGHT_RADIANCE * lb)
                continue
            if d[1] >= 0.0:
                continue
            t = -camera[1] / d[1]
            p = camera + t * d
            if not z_near <= p[2] <= z_far or abs(p[0]) > 4.0:
                continue
            k = min(int((z_far - p[2]) / (z_far - z_near) * strips.shape[0]), strips.shape[0] - 1)
            roughness = strips[k]
            v = camera - p
            v /= math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            if split < 0 or x < split:
                r, g, b = _shade_ltc(n, v, p, roughness, t1, t2, kind, quad, params, texels, offsets,
                                     sizes, normal_frame)
                out[y, x, 0], out[y, x, 1], out[y, x, 2] = r, g, b
                pixel_ltc[y, x] = (r + g + b) / 3.0
            if split < 0 or x >= split:
                r, g, b = _shade_quadrature(n, v, p, roughness, t1, t2, grid, kind, quad, params,
                                            texels, offsets, sizes, normal_frame)
                out[y, x, 0], out[y, x, 1], out[y, x, 2] = r, g, b
                pixel_bf[y, x] = (r + g + b) / 3.0
    return out, pixel_ltc, pixel_bf


@njit(**NJIT)
def _shade_ltc(n, v, p, roughness, t1, t2, kind, quad, params, texels, offsets, sizes, normal_frame):
    """The floor's colour at p by the LTC (and Lambert's closed forms)."""
    if kind == 0:                                         # as it always was: bit for bit
        diffuse = ALBEDO * lambert_form_factor(n, p, quad)
        ff, magnitude, fresnel = ltc_terms(t1, t2, n, v, p, roughness, quad)
        c = LIGHT_RADIANCE * (diffuse + ff * (F0 * magnitude + (1.0 - F0) * fresnel))
        return c, c, c
    sr, sg, sb, dr, dg, db = light_ltc(n, v, p, roughness, t1, t2, kind, quad, params, texels,
                                       offsets, sizes, normal_frame)
    return (LIGHT_RADIANCE * (ALBEDO * dr + sr), LIGHT_RADIANCE * (ALBEDO * dg + sg),
            LIGHT_RADIANCE * (ALBEDO * db + sb))


@njit(**NJIT)
def _shade_quadrature(n, v, p, roughness, t1, t2, grid, kind, quad, params, texels, offsets, sizes,
                      normal_frame):
    """The floor's colour at p by brute force: the specular by quadrature; the diffuse by
    Lambert's closed form where it is exact (rectangle, disk, sphere), else by the midpoint rule
    over the light's surface."""
    if kind == 0:
        diffuse = ALBEDO * lambert_form_factor(n, p, quad)
        c = LIGHT_RADIANCE * (diffuse + ggx_quad_quadrature(n, v, p, roughness * roughness, quad,
                                                            grid, F0))
        return c, c, c
    sr, sg, sb = light_quadrature(n, v, p, roughness * roughness, kind, quad, params, texels, offsets,
                                  sizes, SHAPE_GRID, F0)
    if kind == 1 or kind == 4:
        dr, dg, db = light_area_diffuse(n, p, kind, quad, params, texels, offsets, sizes)
    else:
        dr = dg = db = light_ltc(n, v, p, roughness, t1, t2, kind, quad, params, texels, offsets,
                                 sizes, normal_frame)[3]
    return (LIGHT_RADIANCE * (ALBEDO * dr + sr), LIGHT_RADIANCE * (ALBEDO * dg + sg),
            LIGHT_RADIANCE * (ALBEDO * db + sb))


def render(tables, width=768, split=None, strips=ROUGHNESS_STRIPS, light=None):
    """(linear image, LTC pixel radiance, brute-force pixel radiance) of the scene: LTC left
    of column `split` (default: the middle), brute force right of it; split = -1: both
    everywhere. `strips`: the floor's roughness, nearest strip first. `light`: a SceneLight
    (default: the rectangle)."""
    height = width // 2
    split = width // 2 if split is None else split
    light = light or SceneLight("quad")
    camera = np.array(CAMERA)
    forward = np.array(TARGET) - camera
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in tables)
    return _render(width, height, camera, forward, right, up, math.tan(math.radians(30.0)),
                   np.array(strips, np.float64), FLOOR_Z[0], FLOOR_Z[1], t1, t2, BRUTE_FORCE_GRID,
                   split, *light.kernel_args())


def error_inset(tables, width, light=None):
    """|LTC - brute force| / (the pixel's radiance) over the floor, from a render at a quarter of
    the width: grey from 0 (black) to INSET_RANGE (white); and the floor's mean of it."""
    _, ltc, bf = render(tables, width // INSET_SCALE, split=-1, light=light)
    floor = bf >= 0
    err = np.where(floor, np.abs(ltc - bf) / np.maximum(bf, 1e-6), 0.0)
    return np.repeat(np.clip(err / INSET_RANGE, 0, 1)[..., None], 3, axis=2), float(err[floor].mean())


LIGHT_WORDS = {"quad": "a rectangular light", "textured": "a textured rectangular light",
               "disk": "a disk light", "sphere": "a sphere light", "tube": "a tube light"}


def area_preview_image(tables, width=768, exposure=0.0, source="envbake.ltc_tables()", light=None):
    """The picture: tone-mapped floor, the inset in the top left corner, a caption."""
    light = light or SceneLight("quad")
    linear, _, _ = render(tables, width, light=light)
    img = tonemap(linear, exposure)
    inset, mean_error = error_inset(tables, width, light)
    ih, iw = inset.shape[:2]
    img[4:4 + ih, 4:4 + iw] = inset                         # already display-referred
    img[4 + ih:6 + ih, 4:4 + iw] = 1.0
    lines = [f"envbake area-light preview of {source}: floor strips of roughness "
             f"{', '.join(f'{r:g}' for r in ROUGHNESS_STRIPS)} (nearest first), F0 {F0}, albedo "
             f"{ALBEDO}; {LIGHT_WORDS[light.name]} of radiance {LIGHT_RADIANCE}"
             + (" x its texture" if light.name == "textured" else ""),
             f"left: LTC (the tables), right: brute force "
             f"({BRUTE_FORCE_GRID if light.kind == 0 else SHAPE_GRID}^2 GGX samples per pixel"
             + ("" if light.name in ("quad", "disk", "sphere") else "; the diffuse over the light's surface")
             + "); inset: |LTC - brute force| / pixel radiance, 0 (black) .. "
             f"{INSET_RANGE * 100:.0f}% (white), floor mean {mean_error * 100:.2f}%; tone "
             f"mapping ACES filmic, exposure {exposure:+g} EV"]
    return np.concatenate([img, caption(width, lines)])
