"""World frames of engines that differ from envbake's (right-handed, +Y up).

Three options, applied to the file's directions in this order, as one orthogonal matrix F
(world direction = F @ file direction):

    F = U M R          R: --rotate DEG, a right-handed turn about the file's +Y axis
                          (+90 takes what the file shows at +X to -Z);
                       M: --mirror x|z, the file's x or z axis negated (a horizontal one:
                          the handedness flips, the sky stays up);
                       U: --up z, the file's +Y turned onto +Z by a right-handed quarter
                          turn about +X, (x, y, z) -> (x, -z, y) (glTF's Y-up to Z-up).

Kernels sample the file at F^T w for a world direction w and integrate its texels at F d,
so an exact frame costs no resampling.
"""
import math

import numpy as np

from ..errors import UsageError

UP = {"y": np.eye(3), "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])}
MIRROR = {None: np.eye(3), "x": np.diag([-1.0, 1.0, 1.0]), "z": np.diag([1.0, 1.0, -1.0])}


def rotation_about_y(degrees):
    """Right-handed rotation by `degrees` about +Y; exact for multiples of 90."""
    quarter, rest = divmod(float(degrees), 90.0)
    if rest == 0.0:
        c, s = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][int(quarter) % 4]
    else:
        t = math.radians(degrees)
        c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def frame_matrix(rotate=0.0, up="y", mirror=None):
    """F = U M R (see the module docstring)."""
    if up not in UP:
        raise UsageError(f"--up {up!r}: use y or z")
    if mirror not in MIRROR:
        raise UsageError(f"--mirror {mirror!r}: use x or z")
    if not math.isfinite(float(rotate)):
        raise UsageError(f"--rotate {rotate}: give a finite angle in degrees")
    return UP[up] @ MIRROR[mirror] @ rotation_about_y(rotate)


def is_identity(rotate=0.0, up="y", mirror=None):
    return float(rotate) % 360.0 == 0.0 and up == "y" and mirror is None


def summary(rotate=0.0, up="y", mirror=None):
    """One line for file metadata (envbake:frame)."""
    m = frame_matrix(rotate, up, mirror).round(12).tolist()
    return (f"rotate {float(rotate):g} deg about +Y, mirror {mirror or 'none'}, up {up}; "
            f"world direction = {m} @ file direction")


def describe(rotate=0.0, up="y", mirror=None):
    """The frame options as recorded in manifests and file metadata."""
    return {"rotate_degrees": float(rotate), "up": up, "mirror": mirror or "none",
            "matrix": frame_matrix(rotate, up, mirror).round(12).tolist(),
            "meaning": "world direction = matrix @ file direction (envbake world: right-handed, "
                       "+Y up unless up = z)"}


def _combinations():
    combos = [(rotate, up, mirror) for up in UP for mirror in MIRROR for rotate in (0, 90, 180, 270)]
    return sorted(combos, key=lambda c: (c[0] != 0) + (c[1] != "y") + (c[2] is not None))


def options_for(matrix):
    """(rotate, up, mirror), in multiples of 90 degrees and with the fewest options, whose
    frame is `matrix`; None when no combination of the three options gives it."""
    for rotate, up, mirror in _combinations():
        if np.allclose(frame_matrix(rotate, up, mirror), matrix, atol=1e-9):
            return rotate, up, mirror
    return None


def command_line(rotate=0.0, up="y", mirror=None):
    """The options as typed: '--rotate 90 --mirror x', or '' for the identity."""
    words = []
    if float(rotate) % 360.0:
        words.append(f"--rotate {float(rotate):g}")
    if up != "y":
        words.append(f"--up {up}")
    if mirror is not None:
        words.append(f"--mirror {mirror}")
    return " ".join(words)
