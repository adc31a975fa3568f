"""Cross and strip layouts of a cube map in one image (SPEC.md), as plain array slicing.

Horizontal cross 4:3: row 1 holds -X +Z +X -Z, +Y above +Z, -Y below +Z, every face as the
face table stores it. Vertical cross 3:4: the same column -X +Z +X in row 1, +Y above and -Y
below +Z, and -Z below -Y rotated by 180 degrees. Strips 6:1 and 1:6 hold the faces in order.
"""
import numpy as np

from ..errors import InputError

# aspect (width, height) in face units -> layout name
ASPECTS = {(2, 1): "latlong", (4, 3): "hcross", (3, 4): "vcross", (6, 1): "hstrip", (1, 6): "vstrip"}
SUPPORTED = "2:1 latlong, 4:3 horizontal cross, 3:4 vertical cross, 6:1 horizontal strip, 1:6 vertical strip"
LATLONG_TOLERANCE = 0.02     # a latlong within 2% of 2:1 is read as one (its mapping needs no exact 2:1)
CUBE_LAYOUTS = ("hcross", "vcross", "hstrip", "vstrip")

# (column, row) of each face in a cross, in face order +X -X +Y -Y +Z -Z
_HCROSS = ((2, 1), (0, 1), (1, 0), (1, 2), (1, 1), (3, 1))
_VCROSS = ((2, 1), (0, 1), (1, 0), (1, 2), (1, 1), (1, 3))
_CELLS = {
    "hcross": (4, 3, _HCROSS),
    "vcross": (3, 4, _VCROSS),
    "hstrip": (6, 1, tuple((f, 0) for f in range(6))),
    "vstrip": (1, 6, tuple((0, f) for f in range(6))),
}


def near_latlong(width, height):
    """Whether a width x height image is a latlong but not exactly 2:1 (within 2%)."""
    return width != 2 * height and abs(width / (2.0 * height) - 1.0) <= LATLONG_TOLERANCE


def detect_layout(width, height, source="input"):
    """Layout name from an image's aspect ratio (a latlong within 2% of 2:1, near_latlong);
    InputError listing the supported ones."""
    if near_latlong(width, height):
        return "latlong"
    for (aw, ah), name in ASPECTS.items():
        if width * ah == height * aw:
            if width % aw or height % ah:
                raise InputError(
                    f"{source}: {width}x{height} looks like a {name} but its faces are not "
                    f"whole texels; resize it to a multiple of {aw}x{ah}")
            return name
    if abs(width / (2.0 * height) - 1.0) < 0.1:
        raise InputError(
            f"{source}: a {width}x{height} image is {width / height:.4g}:1, too far from a 2:1 "
            f"latlong (equirectangular) map to read as one (envbake takes 2:1 within "
            f"{LATLONG_TOLERANCE:.0%}); resize it to {2 * height}x{height} or "
            f"{width}x{max(1, round(width / 2))}")
    for (aw, ah), name in ASPECTS.items():
        if abs(width * ah / (height * aw) - 1.0) < 0.05:
            raise InputError(
                f"{source}: a {width}x{height} image is nearly a {name} but its faces would be "
                f"{width / aw:g}x{height / ah:g}, not square; crop or resize it to {aw}:{ah} "
                f"(supported: {SUPPORTED})")
    raise InputError(
        f"{source}: a {width}x{height} image has no known layout (aspect ratio "
        f"{width / height:.4g}); supported: {SUPPORTED}")


def faces_from_layout(img, layout):
    """Cut a cross or strip image (H, W, C) into faces (6, n, n, C)."""
    cols, rows, cells = _CELLS[layout]
    n = img.shape[1] // cols
    faces = np.empty((6, n, n) + img.shape[2:], img.dtype)
    for face, (c, r) in enumerate(cells):
        faces[face] = img[r * n:(r + 1) * n, c * n:(c + 1) * n]
    if layout == "vcross":
        faces[5] = faces[5][::-1, ::-1]
    return faces


def layout_from_faces(faces, layout, fill=0.0):
    """Assemble faces (6, n, n, C) into a cross or strip image; empty cross cells get `fill`."""
    cols, rows, cells = _CELLS[layout]
    n = faces.shape[1]
    img = np.full((rows * n, cols * n) + faces.shape[3:], fill, faces.dtype)
    for face, (c, r) in enumerate(cells):
        f = faces[face][::-1, ::-1] if (layout == "vcross" and face == 5) else faces[face]
        img[r * n:(r + 1) * n, c * n:(c + 1) * n] = f
    return img
