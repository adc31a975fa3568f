"""Babylon.js environment files (.env), as Babylon.js 9's EnvironmentTextureTools reads them
(packages/dev/core/src/Misc/environmentTextureTools.ts: GetEnvInfo,
CreateRadianceImageDataArrayBufferViews, UploadEnvSpherical; the RGBD codec is toRGBD /
fromRGBD of Shaders/ShadersInclude/helperFunctions.fx).

    magic     86 16 87 96 F6 D6 96 36
    manifest  JSON, ASCII, ended by one 0 byte:
              {"version": 2, "width": N, "imageType": "image/png",
               "irradiance": {"x", "y", "z", "xx", "yy", "zz", "yz", "zx", "xy": [r, g, b]},
               "specular": {"mipmaps": [{"length", "position"}, ...], "lodGenerationScale": s}}
    payload   one PNG per level (log2(N) + 1 of them, down to 1 x 1) per face (+X -X +Y -Y
              +Z -Z), at the positions the manifest gives (from the end of the manifest)

Each PNG holds RGBD: for linear c with m = max(c.r, c.g, c.b),

    +-------------------------------------------------------------------+
    |  D = clamp(floor(max(255 / m, 1)), 1, 255)        (alpha byte)    |
    |  rgb bytes = round(255 (c D / 255)^(1/2.2))                       |
    |  decoded   c = (rgb/255)^2.2 / (D/255)                            |
    +-------------------------------------------------------------------+

so the largest value a texel can hold is 255 (D = 1); brighter ones are clamped, with one
warning. Babylon uploads each PNG with invertY, so a face's row 0 is the PNG's last row.
The PNGs are written by OpenImageIO.
"""
import json
import logging
import os
import tempfile

import numpy as np

from ..errors import UsageError

log = logging.getLogger("envbake")

MAGIC = bytes([0x86, 0x16, 0x87, 0x96, 0xF6, 0xD6, 0x96, 0x36])
RGBD_MAX = 255.0
GAMMA = 2.2
POLYNOMIAL_TERMS = ("x", "y", "z", "xx", "yy", "zz", "yz", "zx", "xy")


def rgbd_encode(rgb, gamma=GAMMA):
    """Linear (..., 3) float -> RGBD bytes (..., 4) uint8, as Babylon's toRGBD (gamma 1: the
    rgb bytes linear, RGBD as EXT_lights_image_based's text describes it)."""
    rgb = np.maximum(np.asarray(rgb, np.float64), 0.0)
    m = np.maximum(rgb.max(-1), 1e-7)
    d = np.clip(np.floor(np.maximum(RGBD_MAX / m, 1.0)), 1.0, 255.0)
    scaled = np.clip(rgb * (d / 255.0)[..., None], 0.0, 1.0) ** (1.0 / gamma)
    out = np.empty(rgb.shape[:-1] + (4,), np.uint8)
    out[..., :3] = np.round(scaled * 255.0)
    out[..., 3] = d
    return out


def rgbd_decode(rgbd, gamma=GAMMA):
    """RGBD bytes (..., 4) -> linear (..., 3) float32, as Babylon's fromRGBD."""
    rgbd = np.asarray(rgbd, np.float64) / 255.0
    return ((rgbd[..., :3] ** gamma) / rgbd[..., 3:4]).astype(np.float32)


def png_bytes(pixels, directory):
    """A PNG of (h, w, 4) uint8 RGBD pixels (alpha as data), written by OpenImageIO through a
    file in `directory`."""
    import OpenImageIO as oiio
    h, w = pixels.shape[:2]
    spec = oiio.ImageSpec(w, h, 4, "uint8")
    spec.attribute("oiio:UnassociatedAlpha", 1)       # RGBD's alpha is data, not coverage
    spec.channelnames = ("R", "G", "B", "A")
    spec.attribute("DateTime", "")                    # no time stamp: reproducible files
    path = os.path.join(directory, "face.png")
    out = oiio.ImageOutput.create(path)
    if out is None or not out.open(path, spec) or not out.write_image(np.ascontiguousarray(pixels)):
        raise UsageError(f"cannot encode a PNG: {oiio.geterror().strip()}")
    out.close()
    with open(path, "rb") as f:
        return f.read()


def encode_env(levels, polynomial, lod_generation_scale, target=".env file"):
    """Bytes of a .env. levels: log2(N) + 1 arrays (6, n, n, 3), face rows top first as
    envbake stores cube faces; polynomial: dict of POLYNOMIAL_TERMS -> [r, g, b]."""
    size = levels[0].shape[1]
    if len(levels) != size.bit_length():
        raise UsageError(f"{target}: Babylon.js reads {size.bit_length()} levels for a {size} "
                         f"face (down to 1 x 1), not {len(levels)}")
    over = sum(int((np.asarray(lv) > RGBD_MAX).sum()) for lv in levels)
    if over:
        log.warning("%s: clamped %d values above %g, the largest Babylon.js's RGBD PNGs hold",
                    target, over, RGBD_MAX)
    images = []
    with tempfile.TemporaryDirectory(prefix="envbake-env-") as directory:
        for level in levels:
            for face in range(6):
                images.append(png_bytes(rgbd_encode(level[face][::-1]), directory))
    mipmaps, position = [], 0
    for data in images:
        mipmaps.append({"length": len(data), "position": position})
        position += len(data)
    manifest = {"version": 2, "width": size, "imageType": "image/png",
                "irradiance": {k: [float(v) for v in polynomial[k]] for k in POLYNOMIAL_TERMS},
                "specular": {"mipmaps": mipmaps, "lodGenerationScale": lod_generation_scale}}
    text = json.dumps(manifest, separators=(",", ":")).encode("ascii")
    return MAGIC + text + b"\0" + b"".join(images)


def decode_env(data, source=".env file"):
    """(manifest dict, levels [(6, n, n, 3) float32], rows top first) of a .env."""
    from ..errors import InputError
    if data[:8] != MAGIC:
        raise InputError(f"{source}: not a Babylon.js .env file (no magic bytes)")
    end = data.index(b"\0", 8) if b"\0" in data[8:] else -1
    if end < 0:
        raise InputError(f"{source}: .env manifest has no end")
    manifest = json.loads(data[8:end].decode("ascii"))
    base = end + 1
    size = manifest["width"]
    levels = []
    mipmaps = manifest["specular"]["mipmaps"]
    if len(mipmaps) != 6 * size.bit_length():
        raise InputError(f"{source}: {len(mipmaps)} images for a {size} face; Babylon.js reads "
                         f"{6 * size.bit_length()}")
    with tempfile.TemporaryDirectory(prefix="envbake-env-") as directory:
        for m in range(size.bit_length()):
            n = max(1, size >> m)
            level = np.empty((6, n, n, 3), np.float32)
            for face in range(6):
                entry = mipmaps[6 * m + face]
                png = data[base + entry["position"]:base + entry["position"] + entry["length"]]
                pixels = png_pixels(png, directory, f"{source}: level {m} face {face}", n)
                level[face] = rgbd_decode(pixels)[::-1]
            levels.append(level)
    return manifest, levels


def png_pixels(data, directory, what, size):
    """(size, size, 4) uint8 of a PNG's bytes, alpha as stored (RGBD's D, not multiplied in);
    InputError naming `what` when it is not a PNG of that size."""
    import OpenImageIO as oiio
    from ..errors import InputError
    path = os.path.join(directory, "face.png")
    with open(path, "wb") as f:
        f.write(data)
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(path, config)
    if inp is None:
        raise InputError(f"{what} is not a PNG")
    spec = inp.spec()
    if (spec.width, spec.height, spec.nchannels) != (size, size, 4):
        inp.close()
        raise InputError(f"{what} is {spec.width} x {spec.height} with {spec.nchannels} channels; "
                         f"an RGBD face of this level is {size} x {size} RGBA")
    pixels = inp.read_image(0, 0, 0, 4, "uint8")
    inp.close()
    return pixels.reshape(size, size, 4)


# Babylon's SH3ylmBasisConstants (Maths/sphericalPolynomial.ts): envbake's basis with the
# Condon-Shortley sign on l1-1, l11, l2-1 and l21
BABYLON_SH_SIGNS = np.array([1, -1, 1, -1, 1, -1, 1, -1, 1], np.float64)[:, None]


def babylon_harmonics(rows):
    """9 SH rows of envbake's basis (SPEC.md) as Babylon's SphericalHarmonics holds them (the
    same function: the four Condon-Shortley signs moved onto the coefficients); its own
    inverse."""
    c = np.asarray(rows, np.float64)[:9]
    if c.shape != (9, 3):
        raise UsageError("Babylon.js's spherical harmonics are 3 bands (9 rows)")
    return c * BABYLON_SH_SIGNS


def babylon_polynomial(irradiance):
    """Babylon's spherical polynomial from envbake's 9 E/pi SH rows (SH_BASIS of SPEC.md).

    Babylon's basis has the Condon-Shortley sign on l1_1, l11, l2_1, l21; its harmonics H
    hold E/pi (CubeMapToSphericalPolynomialTools: radiance SH x A_l / pi), and its shader
    evaluates the polynomial's harmonics (SphericalHarmonics.FromPolynomial, then
    preScaleForRendering) as sum H_lm Y_lm(n) = E/pi. The polynomial is
    SphericalPolynomial.updateFromHarmonics of H, with Babylon's own constants, so that its
    FromPolynomial gives H back (to their 6 digits)."""
    l00, l1_1, l10, l11, l2_2, l2_1, l20, l21, l22 = babylon_harmonics(irradiance)
    p = {"x": -1.02333 * l11, "y": -1.02333 * l1_1, "z": 1.02333 * l10,
         "xx": 0.886277 * l00 - 0.247708 * l20 + 0.429043 * l22,
         "yy": 0.886277 * l00 - 0.247708 * l20 - 0.429043 * l22,
         "zz": 0.886277 * l00 + 0.495417 * l20,
         "yz": -0.858086 * l2_1, "zx": -0.858086 * l21, "xy": 0.858086 * l2_2}
    return {k: (v / np.pi).tolist() for k, v in p.items()}
