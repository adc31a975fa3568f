"""What the engine tests share: a test environment with a direction-coded sky and one small
sun off every axis (so a mirror or a turn of the world shows), envbake's CPU preview of the
sphere grid the engine pages draw (tests/browser/*_spheres.html: 768 x 256, two rows of six),
and per-sphere differences of 8-bit pictures."""
import numpy as np

from envbake.io.images import write_image
from envbake.render.preview import load_bake, render_spheres

WIDTH, HEIGHT, COLS = 768, 256, 6
SUN = np.array([0.5, 0.6, 0.62]) / np.linalg.norm([0.5, 0.6, 0.62])
SUN_RGB = (200.0, 180.0, 150.0)      # below 255, what a Babylon.js .env can hold


def spot_environment(path, width=256):
    """A latlong .hdr (envbake's latlong convention): 0.6 (0.5 + 0.4 d) and a 4-degree sun."""
    h, w = width // 2, width
    v, u = (np.mgrid[0:h, 0:w] + 0.5) / np.array([h, w])[:, None, None]
    theta, phi = v * np.pi, (2 * u - 1) * np.pi
    x, y, z = np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)
    img = np.stack([0.5 + 0.4 * x, 0.5 + 0.4 * y, 0.5 + 0.4 * z], -1) * 0.6
    img[x * SUN[0] + y * SUN[1] + z * SUN[2] > np.cos(np.radians(4.0))] = SUN_RGB
    write_image(path, img.astype(np.float32), "float")
    return path


def preview_pixels(bake_dir):
    """envbake's preview of the grid, as the pages write it: clamp(linear)^(1/2.2) in 8 bits;
    and the mask of each sphere's inner 90% disc."""
    img, lay = render_spheres(load_bake(bake_dir), width=WIDTH, cols=COLS, supersample=2)
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH] + 0.5
    discs = {}
    for row in range(2):
        for col in range(COLS):
            cx, cy = lay["centre"](row, col)
            discs[row, col] = (xx - cx) ** 2 + (yy - cy) ** 2 <= (0.9 * lay["radius"]) ** 2
    return np.round(np.clip(img, 0, 1) ** (1 / 2.2) * 255), discs


def sphere_differences(a, b, discs):
    """{(row, col): mean |a - b| over that sphere's disc}, in 8-bit levels."""
    d = np.abs(np.asarray(a, float) - np.asarray(b, float)).mean(axis=2)
    return {k: float(d[m].mean()) for k, m in discs.items()}
