"""Random configurations of shaped and textured area lights, and the light textures they are
judged with (tests and benchmarks/area_lights.py share them).

Shading frame: n = +Z, v = (sin theta, 0, cos theta). Every light sits 1 to 3 units from the
shading point in a random direction: half of them near the mirror direction (where the lobe
is), the others anywhere above the horizon, a sixth across it.
"""
import math

import numpy as np

BANDS = (("0-0.33", 0.0, 0.33), ("0.33-0.66", 0.33, 0.66), ("0.66-1", 0.66, 1.01))
COUNT = 200


def view(NoV):
    return np.array([math.sqrt(1 - NoV * NoV), 0.0, NoV])


def _placement(rng, k):
    """(roughness, NoV, centre, e1, e2): a light's frame facing the eye, tilted up to 45 deg."""
    r = float(rng.uniform(0.02, 1.0))
    NoV = float(rng.uniform(0.05, 1.0))
    v = view(NoV)
    if k % 2 == 0:
        d = np.array([-v[0], 0.0, v[2]]) + rng.normal(size=3) * 0.5 * max(r, 0.1)
    else:
        d = rng.normal(size=3)
        d[2] = abs(d[2])
    if k % 6 == 1:
        d[2] = rng.uniform(-0.2, 0.15)                           # across the horizon
    d /= np.linalg.norm(d)
    centre = d * rng.uniform(1.0, 3.0)
    return (r, NoV, centre) + light_axes(rng, d)


def light_axes(rng, d):
    """Two unit axes of a light whose centre lies along d (unit): e1 random across d, e2
    across both, tilted towards d by up to 0.8 radians."""
    e1 = np.cross(d, rng.normal(size=3))
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    tilt = rng.uniform(-0.8, 0.8)
    return e1, math.cos(tilt) * e2 + math.sin(tilt) * d


def shape_cases(kind, count=COUNT, seed=0):
    """[(roughness, NoV, shape)] for kind 'disk' ((centre, u, v), u, v conjugate semi-axes,
    some ellipses), 'sphere' ((centre, radius)) or 'tube' ((p0, p1, radius))."""
    rng = np.random.default_rng(seed + {"disk": 0, "sphere": 1, "tube": 2}[kind])
    out = []
    for k in range(count):
        r, NoV, c, e1, e2 = _placement(rng, k)
        size = float(rng.uniform(0.1, 0.8))
        if kind == "disk":
            shape = (c, size * e1, size * (1.0 if k % 3 else rng.uniform(0.3, 1.0)) * e2)
        elif kind == "sphere":
            shape = (c, size * 0.8)
        else:
            length = rng.uniform(1.0, 4.0) * size
            shape = (c - length * e1, c + length * e1, size * rng.uniform(0.03, 0.2))
        out.append((r, NoV, shape))
    return out


def quad_cases(count=COUNT, seed=3, aspect=1.0):
    """[(roughness, NoV, quad (4, 3))]: rectangles, vertex 0 -> 1 the u axis, 0 -> 3 v, their
    sides in the ratio of the texture (texels square on the light)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        r, NoV, c, e1, e2 = _placement(rng, k)
        hw = float(rng.uniform(0.2, 1.2))
        hh = hw * aspect
        out.append((r, NoV, np.array([c - hw * e1 - hh * e2, c + hw * e1 - hh * e2,
                                      c + hw * e1 + hh * e2, c - hw * e1 + hh * e2])))
    return out


def polygon_of(kind, shape, sides=64):
    """The polygon the LTC's polygon integral is judged on for the same shape: a 64-gon of the
    same area for an ellipse and for a sphere's cap rim (its tangent circle), the rectangle a
    tube shows the shading point (the origin)."""
    if kind == "tube":
        p0, p1, radius = shape
        w = (p1 - p0) / np.linalg.norm(p1 - p0)
        f = p0 - (p0 @ w) * w
        k = radius * radius / (f @ f)
        half = radius * math.sqrt(1 - k)
        o = np.cross(w, f)
        o /= np.linalg.norm(o)
        a, b = p0 - k * f, p1 - k * f
        return np.array([a + half * o, b + half * o, b - half * o, a - half * o])
    if kind == "sphere":
        centre, radius = shape
        d2 = centre @ centre
        k = 1 - radius * radius / d2
        rho = radius * math.sqrt(k)
        w = centre / math.sqrt(d2)
        u = np.cross(w, [1.0, 0, 0] if abs(w[0]) < 0.9 else [0, 1.0, 0])
        u /= np.linalg.norm(u)
        shape = (k * centre, rho * u, rho * np.cross(w, u))
    centre, u, v = shape
    # the same area as the ellipse: the 64-gon's radius scaled by sqrt(2 pi / (n sin(2 pi / n)))
    scale = math.sqrt(2 * math.pi / (sides * math.sin(2 * math.pi / sides)))
    t = 2 * math.pi * np.arange(sides) / sides
    return centre + scale * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


def per_band(cases, count):
    """The first `count` cases (roughness first) of each roughness band, in order."""
    out = []
    for _, lo, hi in BANDS:
        out += [c for c in cases if lo <= c[0] < hi][:count]
    return out


def band_means(rows):
    """rows [(roughness, error)] -> {band: (mean error, cases)}."""
    out = {}
    for name, lo, hi in BANDS:
        e = [err for r, err in rows if lo <= r < hi]
        out[name] = (float(np.mean(e)), len(e))
    return out


# --------------------------------------------------------------------------- light textures

def gradient(width, height):
    """A smooth ramp: R along u, G along v, B against both."""
    y, x = np.mgrid[0:height, 0:width] + 0.5
    u, v = x / width, y / height
    return np.stack([u, v, 1 - 0.5 * (u + v)], -1).astype(np.float32)


# a 3 x 5 pixel font: each glyph five rows of three bits
_GLYPHS = {
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111", "3": "111001111001111",
    "4": "101101111001001", "5": "111100111001111", "6": "111100111101111", "7": "111001001001001",
    "8": "111101111101111", "9": "111101111001111", "E": "111100111100111", "N": "101111111111101",
    "V": "101101101101010", "B": "110101110101110", "A": "010101111101101", "K": "101110100110101",
    "L": "100100100100111", "T": "111010010010010", "C": "111100100100111", " ": "000000000000000",
}


def fine_text(width, height, text="ENVBAKE LTC 0123456789 "):
    """Fine text: rows of 3 x 5 glyphs (1 texel apart, lines 7 texels apart), white on a dark
    ground, as a screen's small print."""
    out = np.full((height, width, 3), 0.03, np.float32)
    k = 0
    for top in range(1, height - 5, 7):
        for left in range(1, width - 3, 4):
            glyph = _GLYPHS[text[k % len(text)]]
            k += 1
            bits = np.array([int(b) for b in glyph], bool).reshape(5, 3)
            out[top:top + 5, left:left + 3][bits] = 1.0
    return out


def photograph(hdri_path, width, height):
    """A photograph: a crop of a real HDRI (the middle of its upper half), tone-mapped
    x / (1 + x), negative texels (from the camera's processing) set to 0."""
    from envbake.io.images import read_image
    pixels = read_image(hdri_path).pixels[..., :3]
    H, W = pixels.shape[:2]
    top, left = max(0, H // 4 - height // 2), max(0, W // 2 - width // 2)
    crop = np.maximum(pixels[top:top + height, left:left + width], 0)
    return (crop / (1 + crop)).astype(np.float32)
