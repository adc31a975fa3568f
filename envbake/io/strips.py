"""An image file read a strip of rows at a time (OpenImageIO scanline reads; tiled files too),
so a huge latlong never has to be in memory whole.

`open_rows(path)` gives the header and a reader of rows [y0, y1) as float32 (rows, W, C),
with the same checks and messages as images.read_image.
"""
import contextlib
import os
from dataclasses import dataclass

import numpy as np
import OpenImageIO as oiio

from ..config import MAX_DIMENSION, MAX_STRIP_TEXELS
from ..errors import InputError
from . import exr_header
from .images import _c_stderr_captured, _last_line, _text


@dataclass
class Rows:
    """The first image of a file, open for reading rows."""
    path: str
    format: str
    width: int
    height: int
    channels: int
    envmap: str
    _input: object
    _top: int = 0            # the data window's first row

    @property
    def integer(self):
        """The file stores integer texels (as images.Image.integer)."""
        return str(self._input.spec().format) in ("uint8", "int8", "uint16", "int16", "uint", "int")

    def read(self, y0, y1):
        """Rows y0 .. y1 - 1, float32 (y1 - y0, width, channels)."""
        data = self._input.read_scanlines(0, 0, self._top + y0, self._top + y1, 0, 0,
                                          self.channels, "float")
        err = _text(self._input.geterror)
        if data is None or err or np.size(data) != (y1 - y0) * self.width * self.channels:
            detail = _last_line(err)
            raise InputError(f"{self.path}: truncated or corrupt image data"
                             f"{f' ({detail})' if detail else ''}; re-export or re-download the file")
        return np.asarray(data, np.float32).reshape(y1 - y0, self.width, self.channels)


@contextlib.contextmanager
def open_rows(path):
    """Rows of `path`, or None where the file is not one plain image OpenImageIO reads (a
    missing file, a deep or volume image: images.read_image says what is wrong with it)."""
    path = os.fspath(path)
    inp = None
    if os.path.isfile(path):
        messages = []
        with _c_stderr_captured(messages):
            inp = oiio.ImageInput.open(path)
    if inp is None:
        yield None
        return
    try:
        spec = inp.spec()
        fmt = _text(inp.format_name, "?")
        plain = (not spec.deep and max(1, spec.depth) == 1 and spec.nchannels >= 1
                 and 1 <= spec.width <= MAX_DIMENSION and 1 <= spec.height <= MAX_DIMENSION
                 and spec.width * spec.height <= MAX_STRIP_TEXELS)
        yield Rows(path, fmt, spec.width, spec.height, spec.nchannels,
                   exr_header.envmap(path) if fmt == "openexr" else None, inp, spec.y) if plain else None
    finally:
        inp.close()
