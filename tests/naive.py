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
