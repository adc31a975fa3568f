"""Block-compressed texels. Encoding: BC6H (unsigned half float, 4 x 4 blocks of 16 bytes)
through Intel's ISPC Texture Compressor (PyPI ispc-texcomp). Surfaces smaller than a block, or
not a multiple of 4, are padded to whole blocks by repeating their last row and column, as
both DDS and KTX2 store them. Deterministic: the same texels give the same bytes.

Decoding: BC1-BC7 (BC6H signed or not) through OpenImageIO's DDS reader (its bcdec), which
reads the top level of a 2D texture reliably: the surfaces of one level are stacked into one
tall 2D texture (their blocks one after another are exactly that texture's blocks), decoded
at once, and cut apart."""
import os
import tempfile

import numpy as np

from ..errors import InputError, UsageError

QUALITIES = ("veryfast", "fast", "basic", "slow", "veryslow")


def encode_bc6h(pixels, quality="basic"):
    """Texels (h, w, C >= 3) float, within [0, 65504] -> BC6H_UF16 blocks, row of blocks by
    row of blocks."""
    import ispc_texcomp
    if quality not in QUALITIES:
        raise UsageError(f"--bc6h-quality {quality!r}: use one of {', '.join(QUALITIES)}")
    h, w = pixels.shape[:2]
    ph, pw = -(-h // 4) * 4, -(-w // 4) * 4
    rgba = np.ones((ph, pw, 4), np.float16)
    rgb = np.asarray(pixels[..., :3], np.float32)
    rgb = np.pad(rgb, ((0, ph - h), (0, pw - w), (0, 0)), mode="edge")
    rgba[..., :3] = rgb.astype(np.float16)
    surface = ispc_texcomp.RGBASurface(rgba.tobytes(), pw, ph, pw * 8)
    return ispc_texcomp.compress_blocks_bc6h(surface, ispc_texcomp.BC6HEncSettings.from_profile(quality))


def decode_blocks(buf, fmt, shape, count, source="file"):
    """`count` block-compressed (h, w) surfaces, one after another in `buf` -> float32 (count,
    h, w, fmt.channels): unsigned-normalised formats in 0..1 as stored (no transfer applied),
    BC6H as half floats."""
    import OpenImageIO as oiio
    from .dds_header import header
    h, w = shape
    ph, pw = -(-h // 4) * 4, -(-w // 4) * 4
    with tempfile.TemporaryDirectory(prefix="envbake-bc-") as folder:
        path = os.path.join(folder, "blocks.dds")
        with open(path, "wb") as f:
            f.write(header(fmt, pw, count * ph) + bytes(buf))
        inp = oiio.ImageInput.open(path)
        if inp is None:
            raise InputError(f"{source}: OpenImageIO cannot decode its {fmt.name} blocks "
                             f"({oiio.geterror().strip()})")
        try:
            spec = inp.spec()
            data = inp.read_image(0, 0, 0, spec.nchannels, "float")
        finally:
            inp.close()
    if data is None:
        raise InputError(f"{source}: its {fmt.name} blocks do not decode; re-export the file")
    pixels = np.asarray(data, np.float32).reshape(count, ph, pw, -1)[:, :h, :w]
    channels = pixels.shape[-1]
    if channels < fmt.channels:         # OpenImageIO leaves out what a format lacks
        pad = np.zeros(pixels.shape[:-1] + (fmt.channels - channels,), np.float32)
        pixels = np.concatenate([pixels, pad], -1)
    return np.ascontiguousarray(pixels[..., :fmt.channels])
