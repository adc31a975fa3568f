"""An environment map held in memory: a latlong image or six cube faces of linear RGB."""
from dataclasses import dataclass

import numpy as np

from .lighting import colour


@dataclass
class Environment:
    """kind 'latlong': pixels (H, 2H, 3); kind 'cube': pixels (6, n, n, 3); float32, linear,
    in `colour_space`. `layout` says how the source file stored it."""
    kind: str
    pixels: np.ndarray
    source: str = "<memory>"
    layout: str = ""
    colour_space: str = colour.DEFAULT

    def cube(self, size):
        """The environment as cube faces (6, size, size, 3), area-resampled if needed."""
        if self.kind == "cube" and self.pixels.shape[1] == size:
            return self.pixels
        from .sphere.resample import to_cube
        return to_cube(self.kind, self.pixels, size)

    def latlong(self, width):
        """The environment as a latlong (width/2, width, 3), area-resampled if needed."""
        if self.kind == "latlong" and self.pixels.shape[1] == width:
            return self.pixels
        from .sphere.resample import to_latlong
        return to_latlong(self.kind, self.pixels, width)

    def luminance_weights(self):
        return colour.luminance_weights(self.colour_space)
