"""Generate the small synthetic environments bundled with envbake (with envbake installed:
`python data_synthetic/generate.py`). Each has an answer known in closed form:

- constant.exr     64x32 latlong, radiance 1 everywhere: the white furnace.
- direction.exr    128x64 latlong, L(w) = 0.5 + 0.5 w (colour = direction); linear, so its
                   irradiance E/pi = 0.5 + (1/3) n exactly, and it tells faces apart.
- direction_hcross.exr  the same environment as a 4:3 horizontal cross of 32x32 faces.
- sky_sun.hdr      512x256 latlong sky (blue zenith, bright horizon, dark ground) with a sun
                   disc of angular radius 1.5 deg at elevation 30 deg, azimuth +X, whose
                   radiance is 30,000 times the mean sky radiance.
"""
import math
import os

import numpy as np

from envbake.io.images import write_image
from envbake.io.layouts import layout_from_faces
from envbake.sphere.geometry import cube_directions, latlong_directions

HERE = os.path.dirname(os.path.abspath(__file__))
SUN_DIRECTION = np.array([math.cos(math.radians(30)), math.sin(math.radians(30)), 0.0])
SUN_RADIUS_DEG = 1.5
SUN_RATIO = 30000.0


def direction_coded(d):
    return (0.5 + 0.5 * d).astype(np.float32)


def sky(d):
    """Analytic sky without the sun: (..., 3) radiance for unit directions d (..., 3)."""
    y = d[..., 1:2]
    zenith = np.array([0.25, 0.45, 1.0])
    horizon = np.array([1.0, 0.95, 0.9])
    ground = np.array([0.12, 0.1, 0.08])
    up = np.clip(y, 0, 1)
    s = horizon + (zenith - horizon) * np.sqrt(up)
    return np.where(y >= 0, s, ground + (horizon - ground) * np.exp(8 * np.minimum(y, 0))).astype(np.float32)


def sky_with_sun(d, sky_mean):
    img = sky(d)
    cos_angle = d @ SUN_DIRECTION
    sun = cos_angle >= math.cos(math.radians(SUN_RADIUS_DEG))
    img[sun] = np.array([1.0, 0.95, 0.85], np.float32) * SUN_RATIO * sky_mean
    return img


def sky_sun_latlong(width):
    """The sky_sun environment at any width (benchmarks use 1024 and 4096)."""
    d = latlong_directions(width, width // 2)
    return sky_with_sun(d, float(sky(d).mean()))


def city_latlong(width, seed=7):
    """An 'ordinary' environment with detail at every scale: sky, a skyline of blocks of
    random brightness with lit windows, and a street; no sun."""
    rng = np.random.default_rng(seed)
    h = width // 2
    d = latlong_directions(width, h)
    img = sky(d)
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(h) + 0.5) / h
    elevation = 0.5 - v                                   # +0.5 zenith .. -0.5 nadir (x pi)
    x = 0.0
    while x < 1.0:
        w = rng.uniform(0.01, 0.05)
        top = rng.uniform(0.02, 0.2)
        cols = (u >= x) & (u < x + w)
        rows = (elevation < top) & (elevation > -0.02)
        block = np.outer(rows, cols)
        img[block] = rng.uniform(0.05, 0.6) * np.array([1.0, 0.95, 0.9])
        windows = block & (np.sin(v * h * 0.9)[:, None] > 0.6) & (np.sin(u * width * 1.3)[None, :] > 0.3)
        windows &= rng.uniform(size=block.shape) > 0.3
        img[windows] = rng.uniform(2.0, 8.0) * np.array([1.0, 0.85, 0.6])
        x += w + rng.uniform(0.0, 0.01)
    street = elevation <= -0.02
    img[street] *= (0.6 + 0.4 * (np.sin(u * 40 * np.pi) > 0))[None, :, None]
    return img.astype(np.float32)


def main():
    write_image(os.path.join(HERE, "constant.exr"), np.ones((32, 64, 3), np.float32), "float")
    write_image(os.path.join(HERE, "direction.exr"), direction_coded(latlong_directions(128, 64)),
                "float")
    faces = direction_coded(cube_directions(32))
    write_image(os.path.join(HERE, "direction_hcross.exr"), layout_from_faces(faces, "hcross"), "float")
    d = latlong_directions(512, 256)
    sky_mean = float(sky(d).mean())
    write_image(os.path.join(HERE, "sky_sun.hdr"), sky_with_sun(d, sky_mean), "float")


if __name__ == "__main__":
    main()
