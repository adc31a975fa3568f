"""PlayCanvas's environment atlas (`scene.envAtlas`) and RGBP images, as PlayCanvas 2.23 makes
and reads them (paths under build/playcanvas/src/ of npm playcanvas):

- scene/graphics/env-lighting.js, EnvLighting.generateAtlas: one 512 x 512 RGBA8 texture,
  RGBP, equirect, clamp-to-edge, no mips. Rects (x, y, w, h) in texels, row 0 first:
    level 0, the environment itself, (0, 0, 512, 256), and its mips 1..5 down the diagonal
      (256, 256, 256, 128) ... (496, 496, 16, 8);
    the GGX levels l = 1..6 down the left edge, (0, 256, 256, 128) ... (0, 504, 8, 4), level l
      filtered with specularPower max(1, 2048 >> 2l), which reproject-texture.js turns into
      roughness 1 - log2(power)/11 = 2l/11 (1 at l = 6), alpha = roughness^2;
    the Lambert (ambient) rect, (128, 384, 64, 32).
- scene/graphics/reproject-texture.js: each rect is drawn with seamPixels 1: its inner
  (w - 2) x (h - 2) texels are the panorama, texel (i, j) of the rect at panorama coordinates
  u = (i - 1/2)/(w - 2), v = (j - 1/2)/(h - 2), so the one-texel border holds the continuation
  past the edge: across the seam in u, over the pole in v (the texel half a turn away).
- shader-lib chunks envAtlas.js (mapUv insets every lookup by one texel, the shaders assume
  512), reflectionEnv.js, ambient.js, spherical.js: a lookup in direction d reads the
  panorama at u = atan2(-d.x, d.z)/(2 pi) + 1/2, v = acos(d.y)/pi (row 0 up), so panorama
  direction e of envbake's latlong (u = (1 + atan2(x, -z)/pi)/2, v = acos(y)/pi) is
  PlayCanvas direction (-e.x, e.y, -e.z): PANORAMA_FRAME.
- common/frag/encode.js, decode.js: RGBP. decode c = (rgb (8 - 7 a))^2, at most 64;
  encodeRGBP: g = sqrt(c), m = min(8, max(1, max(g))), a = ceil(255 (1 - (m - 1)/7))/255,
  rgb = g/(8 - 7a), stored as bytes (rounded). Rounding a up makes 8 - 7a smaller than m,
  which clips the largest channel (by up to 7/255 of its square root: 2% of c just above 1);
  envbake rounds a down, so 8 - 7a >= m and nothing but the 8-bit rounding is lost.

This module lays out, encodes and decodes; it computes no lighting.
"""
import logging
import math
import os

import numpy as np

from ..errors import InputError

log = logging.getLogger("envbake")

SIZE = 512
RGBP_MAX = 64.0
# PlayCanvas direction = PANORAMA_FRAME @ envbake-latlong direction of the same (u, v)
PANORAMA_FRAME = ((-1, 0, 0), (0, 1, 0), (0, 0, -1))
SHINY = [(SIZE - (SIZE >> m), SIZE - (SIZE >> m), SIZE >> m, SIZE >> (m + 1)) for m in range(6)]
GGX = {level: (0, SIZE - (SIZE >> level), SIZE >> level, SIZE >> (level + 1)) for level in range(1, 7)}
AMBIENT = (128, 384, 64, 32)
GGX_LEVELS = tuple(GGX)


def ggx_roughness(level):
    """Perceptual roughness of GGX level l (1..6): 1 - log2(max(1, 2048 >> 2l))/11."""
    return 1.0 - math.log2(max(1, 2048 >> (2 * level))) / 11.0


def rect_coordinates(w, h):
    """Panorama (u, v) of every texel of a w x h rect with its one-texel seam: (h, w) each."""
    u = (np.arange(w) - 0.5) / (w - 2)
    v = (np.arange(h) - 0.5) / (h - 2)
    return np.meshgrid(u, v)


def inner_size(rect):
    """(width, height) of a rect's panorama, inside its seam."""
    return rect[2] - 2, rect[3] - 2


def with_seam(inner):
    """A rect (h, w, C) from its panorama (h - 2, w - 2, C): the border continues it, across
    the u seam and over the poles (half a turn away), as reprojectTexture draws it."""
    h, w = inner.shape[0] + 2, inner.shape[1] + 2
    half = (w - 2) // 2
    rows = np.clip(np.arange(h) - 1, 0, h - 3)
    pole = (np.arange(h) == 0) | (np.arange(h) == h - 1)
    cols = (np.arange(w)[None, :] - 1 + np.where(pole, half, 0)[:, None]) % (w - 2)
    return inner[rows[:, None], cols]


def rgbp_encode(linear, target="RGBP image", warn=True):
    """Linear RGB (..., 3) -> RGBP bytes (..., 4), PlayCanvas's encodeRGBP with a rounded down
    (see above); values above 64 are clamped per channel, with one warning that counts them
    (unless warn is False)."""
    c = np.maximum(np.asarray(linear, np.float64), 0.0)
    over = int((c > RGBP_MAX).sum())
    if over and warn:
        log.warning("%s: clamped %d values above %g, the largest PlayCanvas's RGBP holds",
                    target, over, RGBP_MAX)
    g = np.sqrt(np.minimum(c, RGBP_MAX))
    m = np.minimum(8.0, np.maximum(1.0, g.max(-1)))
    a = np.floor((1.0 - (m - 1.0) / 7.0) * 255.0 + 1e-9) / 255.0
    out = np.empty(c.shape[:-1] + (4,), np.uint8)
    out[..., :3] = np.round(np.clip(g / (8.0 - 7.0 * a)[..., None], 0.0, 1.0) * 255.0)
    out[..., 3] = np.round(a * 255.0)
    return out


def rgbp_decode(rgbp):
    """RGBP bytes (..., 4) -> linear (..., 3) float32, PlayCanvas's decodeRGBP."""
    b = np.asarray(rgbp, np.float64) / 255.0
    return ((b[..., :3] * (8.0 - 7.0 * b[..., 3:4])) ** 2).astype(np.float32)


def assemble(shiny, ggx, ambient):
    """The 512 x 512 linear atlas (float, RGB) from the panoramas inside the seams: shiny[m]
    for level 0's mips m = 0..5, ggx[l] for l = 1..6, ambient; texels outside the rects 0."""
    atlas = np.zeros((SIZE, SIZE, 3), np.float32)
    for rect, inner in [*zip(SHINY, shiny), *((GGX[l], ggx[l]) for l in GGX_LEVELS),
                        (AMBIENT, ambient)]:
        x, y, w, h = rect
        if inner.shape[:2] != (h - 2, w - 2):
            raise ValueError(f"rect {rect}: a {w - 2} x {h - 2} panorama, not "
                             f"{inner.shape[1]} x {inner.shape[0]}")
        atlas[y:y + h, x:x + w] = with_seam(np.asarray(inner, np.float32))
    return atlas


def rect_pixels(atlas, rect):
    """The texels of one rect, seam included: (h, w, C)."""
    x, y, w, h = rect
    return atlas[y:y + h, x:x + w]


def write_rgbp_png(path, rgba):
    """Write RGBP bytes (H, W, 4) as a PNG: alpha stored as is (unassociated), no colour
    chunks (sRGB, gAMA, cHRM: the bytes are data), no time stamp; through a temporary file."""
    from .images import write_image
    write_image(path, np.asarray(rgba, np.float32) / 255.0, "uint8",
                {"oiio:UnassociatedAlpha": 1, "oiio:ColorSpace": "Raw"})


def read_rgbp_png(path):
    """(H, W, 3) float32 linear of an RGBP PNG (alpha read as stored, not multiplied in)."""
    import OpenImageIO as oiio
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    inp = oiio.ImageInput.open(os.fspath(path), config)
    if inp is None:
        raise InputError(f"{path}: not a PNG ({oiio.geterror().strip()[:80]})")
    spec = inp.spec()
    pixels = inp.read_image(0, 0, 0, 4, "uint8") if spec.nchannels == 4 else None
    inp.close()
    if pixels is None:
        raise InputError(f"{path}: an RGBP image has 4 channels (RGB and P), not {spec.nchannels}")
    return rgbp_decode(np.asarray(pixels).reshape(spec.height, spec.width, 4))


def read_atlas(path):
    """{"shiny": [panoramas m = 0..5], "ggx": {l: panorama}, "ambient": panorama, "atlas":
    (512, 512, 3)} of an envAtlas PNG, decoded, each panorama inside its seam."""
    atlas = read_rgbp_png(path)
    if atlas.shape[:2] != (SIZE, SIZE):
        raise InputError(f"{path}: a PlayCanvas envAtlas is {SIZE} x {SIZE}, not "
                         f"{atlas.shape[1]} x {atlas.shape[0]}")
    inner = lambda rect: rect_pixels(atlas, rect)[1:-1, 1:-1]
    return {"shiny": [inner(r) for r in SHINY], "ggx": {l: inner(GGX[l]) for l in GGX_LEVELS},
            "ambient": inner(AMBIENT), "atlas": atlas}
