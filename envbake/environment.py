"""An environment map held in memory: a latlong image or six cube faces of linear RGB."""
import logging
from dataclasses import dataclass

import numpy as np

from . import spaces
from .errors import InputError

log = logging.getLogger("envbake")


@dataclass
class Environment:
    """kind 'latlong': pixels (H, 2H, 3); kind 'cube': pixels (6, n, n, 3); float32, linear,
    in `colour_space`. `layout` says how the source file stored it."""
    kind: str
    pixels: np.ndarray
    source: str = "<memory>"
    layout: str = ""
    colour_space: str = spaces.DEFAULT

    def cube(self, size):
        """The environment as cube faces (6, size, size, 3), area-resampled if needed."""
        if self.kind == "cube" and self.pixels.shape[1] == size:
            return self.pixels
        from .resample import to_cube
        return to_cube(self.kind, self.pixels, size)

    def latlong(self, width):
        """The environment as a latlong (width/2, width, 3), area-resampled if needed."""
        if self.kind == "latlong" and self.pixels.shape[1] == width:
            return self.pixels
        from .resample import to_latlong
        return to_latlong(self.kind, self.pixels, width)

    def luminance_weights(self):
        return spaces.luminance_weights(self.colour_space)


def as_rgb(pixels):
    """Keep R, G, B of (..., C) texels: alpha dropped, one channel repeated, two padded."""
    c = pixels.shape[-1]
    if c >= 3:
        return np.ascontiguousarray(pixels[..., :3], np.float32)
    if c == 1:
        return np.ascontiguousarray(np.repeat(pixels, 3, axis=-1), np.float32)
    return np.ascontiguousarray(
        np.concatenate([pixels, np.zeros(pixels.shape[:-1] + (1,), pixels.dtype)], -1), np.float32)


def texel_counts(pixels):
    """Counts of NaN, +-Inf and negative texel values."""
    return (int(np.isnan(pixels).sum()), int(np.isinf(pixels).sum()),
            int((pixels < 0).sum()))


def sanitize_pixels(pixels, source, sanitize=False):
    """Refuse NaN/Inf (or with `sanitize`, replace them and negatives with 0, and say how many);
    clamp stray negatives to 0 with a warning, as radiance cannot be negative."""
    nan, inf, neg = texel_counts(pixels)
    if (nan or inf) and not sanitize:
        raise InputError(f"{source}: {nan} NaN and {inf} Inf texel values; fix the file or "
                         "pass --sanitize to replace them (and negative values) with 0")
    if nan or inf or neg:
        pixels = np.where(np.isfinite(pixels) & (pixels > 0), pixels, 0).astype(np.float32)
        if sanitize:
            log.warning("%s: replaced %d NaN, %d Inf and %d negative texel values with 0",
                        source, nan, inf, neg)
        else:
            log.warning("%s: clamped %d negative texel values to 0 (radiance cannot be negative)",
                        source, neg)
    return pixels
