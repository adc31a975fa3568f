"""The largest image a reader accepts, checked against a header's claims before anything is
allocated for it (a corrupt header can claim 65536 x 65536 in four bytes)."""
from ..config import MAX_DIMENSION, MAX_TEXELS
from ..errors import InputError


def check_dimensions(path, width, height, depth=1, channels=1):
    """InputError naming the claimed size unless it is a non-empty image envbake can hold."""
    if width < 1 or height < 1 or depth < 1 or channels < 1:
        raise InputError(f"{path}: the header claims an empty {width}x{height} image with "
                         f"{channels} channel(s); the file is corrupt")
    if max(width, height) > MAX_DIMENSION or width * height * depth > MAX_TEXELS:
        raise InputError(f"{path}: the header claims a {width}x{height} image"
                         f"{f' x {depth}' if depth > 1 else ''}, larger than envbake reads "
                         f"({MAX_DIMENSION} texels a side, {MAX_TEXELS >> 20} M texels); "
                         "the file is corrupt or needs resizing first")
