"""RGB colour spaces, through colour-science (imported only when a space other than the
default is asked for: it is slow to import and warns about optional packages)."""
import functools
import warnings

import numpy as np

from ..errors import UsageError

DEFAULT = "sRGB"       # linear sRGB / Rec.709 primaries, D65: the working space unless told
# Rec.709 luminance, the Y row of its RGB -> XYZ matrix (IEC 61966-2-1)
_SRGB_LUMINANCE = (0.2126390059, 0.7151686788, 0.0721923154)


@functools.lru_cache(maxsize=1)
def _colour():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour
    return colour


def _is_default(name):
    return name is None or name.strip().lower() in ("srgb", "itu-r bt.709", "rec709", "bt.709", "linear-srgb")


def colour_space(name):
    """colour-science's RGB_Colourspace for `name`, or UsageError listing a few known ones."""
    colour = _colour()
    try:
        return colour.RGB_COLOURSPACES[name]
    except KeyError:
        known = ", ".join(sorted(colour.RGB_COLOURSPACES.keys())[:12])
        raise UsageError(f"unknown colour space {name!r}; colour-science knows e.g. {known}, "
                         "... (see colour.RGB_COLOURSPACES)") from None


def canonical_name(name):
    return DEFAULT if _is_default(name) else colour_space(name).name


def convert(pixels, source_space, target_space):
    """Linear RGB from one space to another (colour-science's matrix, Bradford adaptation)."""
    if canonical_name(source_space) == canonical_name(target_space):
        return pixels
    colour = _colour()
    src = colour.RGB_COLOURSPACES["sRGB"] if _is_default(source_space) else colour_space(source_space)
    dst = colour.RGB_COLOURSPACES["sRGB"] if _is_default(target_space) else colour_space(target_space)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = colour.matrix_RGB_to_RGB(src, dst, chromatic_adaptation_transform="Bradford")
    return np.ascontiguousarray(np.einsum("ij,...j->...i", m, pixels), np.float32)


def luminance_weights(name=None):
    """Weights of R, G, B in luminance Y for linear RGB in space `name`."""
    if _is_default(name):
        return np.array(_SRGB_LUMINANCE)
    return np.asarray(colour_space(name).matrix_RGB_to_XYZ[1], np.float64)


TRANSFERS = ("linear", "srgb")


def srgb_to_linear(values):
    """The sRGB transfer function decoded (IEC 61966-2-1's EOTF): c / 12.92 up to 0.04045,
    ((c + 0.055) / 1.055)^2.4 above; float32. What a GPU does when it samples an sRGB
    texture (checked against colour-science's eotf_sRGB in the tests)."""
    c = np.asarray(values, np.float64)
    linear = np.where(c <= 0.04045, c / 12.92, ((np.maximum(c, 0.04045) + 0.055) / 1.055) ** 2.4)
    return linear.astype(np.float32)
