"""An environment map held in memory: radiance over the sphere of directions, stored as a
latlong image or six cube faces of linear RGB, with the lattice its faces use and the frame
that turns the file's directions into the world's."""
from dataclasses import dataclass, field

import numpy as np

from .geometry import cube_solid_angles, latlong_solid_angles

IDENTITY = np.eye(3)


@dataclass
class Environment:
    """kind 'latlong': pixels (H, 2H, 3); kind 'cube': pixels (6, n, n, 3) on `lattice`
    ('gl': SPEC's table at texel centres, 'exr': OpenEXR's faces, see geometry.py); float32,
    linear, in `colour_space` (a colour-science name; 'sRGB' is linear Rec.709).

    `frame` (3 x 3, orthogonal) maps a direction of the file to the world: the environment's
    radiance towards world direction w is the file's towards frame^T w. Kernels apply it at
    every lookup and to every texel they integrate, so no frame costs a resampling.
    `layout` says how the source file stored the map; `transfer` how its values were
    decoded to linear: 'linear' (as stored) or 'srgb' (an LDR file's sRGB undone); `halvings`,
    how many times a latlong larger than its outputs need was halved by exact 2 x 2 means as
    it was read."""
    kind: str
    pixels: np.ndarray
    source: str = "<memory>"
    layout: str = ""
    colour_space: str = "sRGB"
    lattice: str = "gl"
    frame: np.ndarray = field(default_factory=lambda: IDENTITY.copy())
    transfer: str = "linear"
    halvings: int = 0

    @property
    def plain(self):
        """True when the pixels already are the world on the 'gl' lattice (no frame)."""
        return self.lattice == "gl" and np.array_equal(self.frame, IDENTITY)

    def cube(self, size, lattice="gl"):
        """The environment in the world frame as cube faces (6, size, size, 3) on `lattice`,
        area-resampled where needed."""
        if (self.kind == "cube" and self.pixels.shape[1] == size and self.lattice == lattice
                and np.array_equal(self.frame, IDENTITY)):
            return self.pixels
        from .resample import to_cube
        return to_cube(self, size, lattice)

    def latlong(self, width):
        """The environment in the world frame as a latlong (width/2, width, 3)."""
        if self.kind == "latlong" and self.pixels.shape[1] == width and self.plain:
            return self.pixels
        from .resample import to_latlong
        return to_latlong(self, width)

    def solid_angles(self):
        """Solid angle of every texel, shaped like pixels[..., 0]."""
        if self.kind == "latlong":
            h, w = self.pixels.shape[:2]
            return np.broadcast_to(latlong_solid_angles(w, h)[:, None], (h, w))
        n = self.pixels.shape[1]
        return np.broadcast_to(cube_solid_angles(n, self.lattice), (6, n, n))

    def to_world(self, dirs):
        """File directions (..., 3) turned into world directions."""
        return dirs if np.array_equal(self.frame, IDENTITY) else dirs @ self.frame.T
