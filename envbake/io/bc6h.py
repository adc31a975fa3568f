"""BC6H (unsigned half float, 4 x 4 blocks of 16 bytes) through Intel's ISPC Texture
Compressor (PyPI ispc-texcomp). Surfaces smaller than a block, or not a multiple of 4, are
padded to whole blocks by repeating their last row and column, as both DDS and KTX2 store
them. Deterministic: the same texels give the same bytes."""
import numpy as np

from ..errors import UsageError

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
