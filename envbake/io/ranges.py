"""Values a pixel format can hold: everything envbake writes is clamped into its format, so no
file gets an Inf or a NaN where the data had none.

Half floats (DDS/KTX2 rgba16f, OpenEXR half, BC6H) end at 65504, R11G11B10F at 65024 for R
and G and 64512 for B (its 5-bit mantissa), RGB9E5 at 65408. A sun in a real HDRI can exceed
them: such values are clamped to the largest finite value, with one warning per file that
counts them; unsigned formats take negatives as 0.
"""
import logging

import numpy as np

log = logging.getLogger("envbake")

HALF_MAX = 65504.0
_MAX = {
    "half": HALF_MAX, "rgba16f": HALF_MAX, "rg16f": HALF_MAX, "r16f": HALF_MAX,
    "bc6h": HALF_MAX,
    "r11g11b10f": np.array([65024.0, 65024.0, 64512.0]),
    "rgb9e5": 65408.0,
}
UNSIGNED = ("r11g11b10f", "rgb9e5", "bc6h")


KEEP_THEM = "write rgba32f (--pixel-format rgba32f) to keep them"


def fit_levels(levels, format, target, advice=KEEP_THEM):
    """`levels` (arrays (..., C)) as float32 clamped into `format`; logs one warning naming
    `target` (and `advice`) when values above the format's largest were clamped."""
    top = _MAX.get(format)
    if top is None:                       # float32: holds whatever is finite
        return [np.asarray(lv, np.float32) for lv in levels]
    low = 0.0 if format in UNSIGNED else None
    out, clamped = [], 0
    for lv in levels:
        lv = np.asarray(lv, np.float32)
        limit = np.asarray(top, np.float32)
        if limit.ndim:                    # per channel (R11G11B10F)
            limit = limit[:lv.shape[-1]] if lv.shape[-1] <= 3 else np.concatenate(
                [limit, np.full(lv.shape[-1] - 3, HALF_MAX, np.float32)])
        over = lv > limit
        n = int(over.sum())
        if n or low is not None or (lv < -limit).any():
            lv = np.clip(lv, -limit if low is None else low, limit)
        clamped += n
        out.append(lv)
    if clamped:
        largest = float(np.max(top))
        log.warning("%s: clamped %d values above %g, the largest %s holds; %s", target, clamped,
                    largest, format, advice)
    return out
