"""The 48 symmetries of the cube (24 rotations, each with and without a mirror) and the 8 of a
square face, as they act on cube maps: what a baker with other conventions does to a map.

A symmetry is a signed permutation matrix S. A cube map `faces` read through S holds at
direction d what `faces` holds at S d; on the 'gl' lattice S maps texel centres onto texel
centres, so the permutation is exact (no resampling).
"""
import itertools

import numpy as np

from .geometry import cube_directions, directions_to_texel

AXES = ("x", "y", "z")


def cube_symmetries():
    """The 48 signed permutation matrices, the identity first, then rotations (det +1) before
    reflections, each group in a fixed order."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            s = np.zeros((3, 3))
            for row, (col, sign) in enumerate(zip(perm, signs)):
                s[row, col] = sign
            out.append(s)
    out.sort(key=lambda s: (np.linalg.det(s) < 0, not np.array_equal(s, np.eye(3))))
    return out


def texel_permutation(n, symmetry):
    """Flat texel indices (6 n n,) such that faces.reshape(-1, 3)[index] is the 'gl' cube
    read through `symmetry`."""
    d = cube_directions(n).reshape(-1, 3) @ np.asarray(symmetry, np.float64).T
    face, fx, fy = directions_to_texel(d, n)
    col = np.clip(np.rint(fx).astype(np.int64), 0, n - 1)
    row = np.clip(np.rint(fy).astype(np.int64), 0, n - 1)
    return (face * n + row) * n + col


def read_through(faces, symmetry):
    """A 'gl' cube (6, n, n, C) read through `symmetry` (exact)."""
    n = faces.shape[1]
    flat = faces.reshape(6 * n * n, -1)
    return flat[texel_permutation(n, symmetry)].reshape(faces.shape)


def describe(symmetry):
    """In words: which source direction each of the file's axes holds, e.g.
    '+X holds -Z, +Y holds +Y, +Z holds +X (a rotation)'."""
    s = np.asarray(symmetry)
    parts = []
    for k, axis in enumerate(AXES):
        col = s[:, k]
        j = int(np.argmax(np.abs(col)))
        parts.append(f"+{axis.upper()} holds {'+' if col[j] > 0 else '-'}{AXES[j].upper()}")
    kind = "a rotation" if np.linalg.det(s) > 0 else "a mirror image"
    return ", ".join(parts) + f" ({kind})"


# --------------------------------------------------------------------------- one face

FACE_TRANSFORMS = {
    "as is": lambda f: f,
    "flipped left-right": lambda f: f[:, ::-1],
    "flipped upside down": lambda f: f[::-1],
    "turned 180 degrees": lambda f: f[::-1, ::-1],
    "transposed": lambda f: f.swapaxes(0, 1),
    "turned 90 degrees clockwise": lambda f: f.swapaxes(0, 1)[:, ::-1],
    "turned 90 degrees counter-clockwise": lambda f: f.swapaxes(0, 1)[::-1],
    "anti-transposed": lambda f: f.swapaxes(0, 1)[::-1, ::-1],
}
"""The 8 symmetries of a square face image (rows, columns, ...) by what they do to it as
displayed (row 0 at the top)."""
