"""The definitions of SPEC.md evaluated on a source, for `envbake check`, independently of how
the baker computes them: no hot/residual split, no points, trees, splats or sample sets.

- Specular level 0: the source's area average over each texel of the file's lattice, read as
  boxes or as its bilinear interpolant by the rule of sphere/resample.py (reading()), from
  LEVEL0_SUB_SAMPLES^2 sub-samples a texel (resample.subsampled), not the baker's exact
  overlaps or its symmetries; tested against tests/naive.py's area average.
- Specular level i >= 1, alpha = r_i^2 (or every level of a Phong bake, with (r.l)+^n_i in
  place of D(h)(r.l)+): the definition summed over the source's own texels, each at its
  centre with its solid angle,

      +------------------------------------------------------+
      |             sum_j L_j omega_j D(h_j) (r.w_j)+        |
      |  P(r) = ---------------------------------------      |
      |              sum_j omega_j D(h_j) (r.w_j)+           |
      +------------------------------------------------------+

  after exact 2 x 2 reductions only while the texels stay under 1/16 of the lobe width
  (lobe_width), so a source is summed at full resolution for the narrow lobes. The sum is
  lighting/specular.py's lobe_sum kernel (tested against tests/naive.py's
  prefilter_brute_force); nothing else of the baker is used.
- Exact irradiance: E/pi = (1/pi) sum_j L_j omega_j (n.w_j)+ over the same texels (those
  under 1/16 of the widest lobe), in numpy; the baker's own convolution
  (harmonics.irradiance_at) reduces the source to 64 a face first and is not used here.
"""
import math

import numpy as np

from ..lighting.specular import direct_at, lobe_width
from ..sphere.geometry import cube_directions, cube_solid_angles, latlong_directions, latlong_solid_angles
from ..sphere.resample import (Source, downsample_cube, downsample_latlong, subsampled, to_cube,
                               to_latlong)

LEVEL0_SUB_SAMPLES = 24     # sub-samples a texel side of check's level 0
PANORAMA_SAMPLES = 16       # ... of an engine's equirect level 0, and PANORAMA_SPAN across its
PANORAMA_SPAN = 4096        # width at least: twice the baker's (pipeline/targets.py)
PANORAMA_WIDTH = 512        # wider panoramas are compared after exact 2 x 2 reductions
TEXELS_PER_LOBE = 16.0      # source texels at most 1/16 of the lobe across


def level0(env, n, lattice, index):
    """Specular level 0 of face n on `lattice` at flat texel indices `index` (K, 3): the
    source's area average per texel, by sub-samples."""
    return subsampled(env, "cube", n, lattice, index=index, k=LEVEL0_SUB_SAMPLES)


def panorama_level0(source, width, height):
    """An equirect level 0 of width x height (envbake's latlong mapping of `source`'s world):
    the source's area average over each texel's (u, v) footprint."""
    return to_latlong(source, width, height,
                      min_samples=max(PANORAMA_SAMPLES, -(-PANORAMA_SPAN // width)))


class SourceTexels:
    """The source's texels as points (world direction, L omega, omega), at full resolution
    and after each exact 2 x 2 reduction, built on first use."""

    def __init__(self, env):
        self.env = env
        self._levels = []

    def _level(self, k):
        while len(self._levels) <= k:
            if not self._levels:
                img, kind = self._first()
            else:
                img, kind = self._levels[-1][3], self._levels[-1][4]
                if kind == "cube":
                    if img.shape[1] % 2:
                        return self._levels[-1]
                    img = downsample_cube(img)
                else:
                    if img.shape[0] % 2 or img.shape[1] % 2:
                        return self._levels[-1]
                    img = downsample_latlong(img)
            self._levels.append(self._points(img, kind))
        return self._levels[k]

    def _first(self):
        env = self.env
        img = np.ascontiguousarray(env.pixels, np.float32)
        if env.kind == "cube" and getattr(env, "lattice", "gl") == "exr":
            # OpenEXR's lattice has no exact 2x2 reduction: its area average on the 'gl' lattice
            img = to_cube(Source("cube", img, "exr"), 1 << max(0, img.shape[1].bit_length() - 1))
        return img, env.kind

    def _points(self, img, kind):
        if kind == "cube":
            n = img.shape[1]
            dirs = cube_directions(n).reshape(-1, 3)
            omega = np.broadcast_to(cube_solid_angles(n), img.shape[:3]).reshape(-1)
            angle = 2.0 / n
        else:
            h, w = img.shape[:2]
            dirs = latlong_directions(w, h).reshape(-1, 3)
            omega = np.broadcast_to(latlong_solid_angles(w, h)[:, None], (h, w)).reshape(-1)
            angle = 2.0 * math.pi / w
        dirs = self.env.to_world(dirs.astype(np.float64))
        energy = np.concatenate([img.reshape(-1, 3).astype(np.float64) * omega[:, None],
                                 omega[:, None].astype(np.float64)], axis=1)
        return (angle, np.ascontiguousarray(dirs.T), np.ascontiguousarray(energy.T), img, kind)

    def points_for(self, alpha, exponent=0):
        """(directions (3, N), (L omega, omega) (4, N)) with texels under the lobe / 16."""
        limit = lobe_width(alpha, exponent) / TEXELS_PER_LOBE
        k = 0
        while True:
            nxt = self._level(k + 1)
            if nxt is self._level(k) or nxt[0] > limit:
                break
            k += 1
        _, dirs, energy, _, _ = self._level(k)
        return dirs, energy


def specular(texels, dirs, alpha, exponent=0):
    """P(r) at world directions `dirs` (K, 3) by the direct sum over the source's texels:
    GGX's lobe at alpha, or with exponent n > 0 Phong's (r.l)+^n (SPEC.md, --lobe phong)."""
    src_dirs, energy = texels.points_for(alpha, exponent)
    return direct_at(dirs, src_dirs, energy, alpha, exponent)


def irradiance(texels, dirs):
    """Exact E/pi at world directions `dirs` (K, 3): the clamped-cosine sum over the source's
    texels (the level points_for gives the widest GGX lobe)."""
    src_dirs, energy = texels.points_for(1.0)
    dirs = np.asarray(dirs, np.float64).reshape(-1, 3)
    out = np.empty((dirs.shape[0], 3))
    for start in range(0, dirs.shape[0], 256):
        cosine = np.maximum(dirs[start:start + 256] @ src_dirs, 0.0)
        out[start:start + 256] = cosine @ energy[:3].T / math.pi
    return out
