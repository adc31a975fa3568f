"""`preview --area-light`: a floor lit by a rectangular light, shaded with the LTC tables on
the left half and by brute force on the right, with an error inset and a caption.

Scene: the floor y = 0, seen from (0, 1.5, 3) looking at (0, 0.35, -1.5); strips of perceptual
roughness running across the image, nearest first; a two-sided rectangular light of radiance
LIGHT_RADIANCE above the far end, tilted towards the viewer. Every floor pixel is shaded as a
real-time engine would (the Python API's kernels, lighting/polygon.py):

    +--------------------------------------------------------------------------+
    |  colour = L ( albedo F_lambert  +  specular )                            |
    |  specular = F_ltc(M^-1 quad) (F0 t2.x + (1 - F0) t2.y)        (left)      |
    |           = integral of f (n.l) over the quad, quadrature      (right)    |
    +--------------------------------------------------------------------------+

The inset (top left, at a quarter of the resolution) maps |LTC - brute force| / (the pixel's
radiance) over the whole floor, black 0 to white 10%: how far the LTC moves what one sees.
Tone mapping as the IBL preview's.
"""
import math

import numpy as np
from numba import njit, prange

from ..config import NJIT_PARALLEL
from ..lighting.polygon import ggx_quad_quadrature, lambert_form_factor, ltc_terms, ray_hits_quad
from .preview import caption, tonemap

ROUGHNESS_STRIPS = (0.15, 0.3, 0.5, 0.7, 0.9)
ALBEDO = 0.2
F0 = 0.04
LIGHT_RADIANCE = 12.0
CAMERA = (0.0, 1.5, 3.0)
TARGET = (0.0, 0.35, -1.5)
FLOOR_Z = (-4.0, 2.0)                 # the floor's extent along z; strips split it
BRUTE_FORCE_GRID = 24
INSET_SCALE = 4
INSET_RANGE = 0.10


def light_quad():
    """The rectangle: 2.4 x 0.8 centred at (0, 1.0, -3.2), tilted 35 degrees towards +z."""
    t = math.radians(35.0)
    centre = np.array([0.0, 1.0, -3.2])
    u = np.array([1.2, 0.0, 0.0])
    v = 0.4 * np.array([0.0, math.cos(t), math.sin(t)])
    return np.array([centre + u + v, centre - u + v, centre - u - v, centre + u - v])


@njit(**NJIT_PARALLEL)
def _render(width, height, camera, forward, right, up, tan_half, quad, strips, z_near, z_far,
            t1, t2, grid, split):
    """(image (h, w, 3) linear, LTC pixel radiance (h, w), brute-force pixel radiance (h, w));
    columns x < split shade with the LTC, the others by brute force; both radiances are
    computed where split < 0 (for the inset), -1 off the floor."""
    out = np.zeros((height, width, 3))
    pixel_ltc = np.full((height, width), -1.0)
    pixel_bf = np.full((height, width), -1.0)
    n = np.array([0.0, 1.0, 0.0])
    for y in prange(height):
        for x in range(width):
            sx = (2.0 * (x + 0.5) / width - 1.0) * tan_half
            sy = (1.0 - 2.0 * (y + 0.5) / height) * tan_half * height / width
            d = forward + sx * right + sy * up
            d /= math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            if ray_hits_quad(camera[0], camera[1], camera[2], d[0], d[1], d[2], quad):
                out[y, x] = LIGHT_RADIANCE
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
            diffuse = ALBEDO * lambert_form_factor(n, p, quad)
            s = 0.0
            if split < 0 or x < split:
                ff, magnitude, fresnel = ltc_terms(t1, t2, n, v, p, roughness, quad)
                s = ff * (F0 * magnitude + (1.0 - F0) * fresnel)
                pixel_ltc[y, x] = LIGHT_RADIANCE * (diffuse + s)
            if split < 0 or x >= split:
                s = ggx_quad_quadrature(n, v, p, roughness * roughness, quad, grid, F0)
                pixel_bf[y, x] = LIGHT_RADIANCE * (diffuse + s)
            for c in range(3):
                out[y, x, c] = LIGHT_RADIANCE * (diffuse + s)
    return out, pixel_ltc, pixel_bf


def render(tables, width=768, split=None, strips=ROUGHNESS_STRIPS):
    """(linear image, LTC pixel radiance, brute-force pixel radiance) of the scene: LTC left
    of column `split` (default: the middle), brute force right of it; split = -1: both
    everywhere. `strips`: the floor's roughness, nearest strip first."""
    height = width // 2
    split = width // 2 if split is None else split
    camera = np.array(CAMERA)
    forward = np.array(TARGET) - camera
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in tables)
    return _render(width, height, camera, forward, right, up, math.tan(math.radians(30.0)),
                   light_quad(), np.array(strips, np.float64), FLOOR_Z[0], FLOOR_Z[1], t1, t2,
                   BRUTE_FORCE_GRID, split)


def error_inset(tables, width):
    """|LTC - brute force| / (the pixel's radiance) over the floor, from a render at a quarter of
    the width: grey from 0 (black) to INSET_RANGE (white); and the floor's mean of it."""
    _, ltc, bf = render(tables, width // INSET_SCALE, split=-1)
    floor = bf >= 0
    err = np.where(floor, np.abs(ltc - bf) / np.maximum(bf, 1e-6), 0.0)
    return np.repeat(np.clip(err / INSET_RANGE, 0, 1)[..., None], 3, axis=2), float(err[floor].mean())


def area_preview_image(tables, width=768, exposure=0.0, source="envbake.ltc_tables()"):
    """The picture: tone-mapped floor, the inset in the top left corner, a caption."""
    linear, _, _ = render(tables, width)
    img = tonemap(linear, exposure)
    inset, mean_error = error_inset(tables, width)
    ih, iw = inset.shape[:2]
    img[4:4 + ih, 4:4 + iw] = inset                         # already display-referred
    img[4 + ih:6 + ih, 4:4 + iw] = 1.0
    lines = [f"envbake area-light preview of {source}: floor strips of roughness "
             f"{', '.join(f'{r:g}' for r in ROUGHNESS_STRIPS)} (nearest first), F0 {F0}, albedo "
             f"{ALBEDO}; a rectangular light of radiance {LIGHT_RADIANCE}",
             f"left: LTC (the tables), right: brute force ({BRUTE_FORCE_GRID}^2 GGX samples per "
             f"pixel); inset: |LTC - brute force| / pixel radiance, 0 (black) .. "
             f"{INSET_RANGE * 100:.0f}% (white), floor mean {mean_error * 100:.2f}%; tone "
             f"mapping ACES filmic, exposure {exposure:+g} EV"]
    return np.concatenate([img, caption(width, lines)])
