"""The one family of exceptions the library raises.

The command line maps :class:`InputError` and :class:`UsageError` to exit status 2 and every
other :class:`EnvbakeError` to exit status 1.
"""


class EnvbakeError(Exception):
    """Base class of every error envbake raises on purpose."""


class InputError(EnvbakeError):
    """An input file is missing, unreadable, of an unsupported kind or holds bad texels."""


class UsageError(EnvbakeError):
    """An option or argument has a value envbake cannot work with."""


class OutputError(EnvbakeError):
    """An output could not be written."""


class ShapeError(UsageError, ValueError):
    """A light's shape cannot be shaded: a non-convex or self-intersecting quad, a zero
    radius, a degenerate ellipse (a ValueError too, for callers of the Python API)."""


class LightTextureError(InputError, ValueError):
    """A light texture holds texels no light can emit (NaN, Inf, negative)."""
