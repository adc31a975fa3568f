"""The prefiltered chain of a textured area light (Heitz, Dupuy, Hill & Neubelt 2016, section
5.3, "Textured lights"), with the filter the LTC lookup implies.

A shader approximates the integral of the LTC's clamped cosine D_o times the light's radiance L
over the transformed quad by the integral of D_o alone (the polygon's form factor) times a
fetch from this chain (lighting/textured.py). The fetch stands for the D_o-weighted mean of L
over the quad. Seen from the eye, a plane at distance h gives each of its points x the weight
D_o(x/|x|) dw/dA = (x.z) h / (pi |x|^4); for a plane facing the eye that is

    +---------------------------------------------------------------------------------+
    |  K_h(rho) = h^2 / (pi (h^2 + rho^2)^2)     (rho: distance from the foot point)  |
    +---------------------------------------------------------------------------------+

the form factor density of the plane, a heavy-tailed kernel whose integral over a
rectangle is the form factor of that rectangle (closed form, below). So level k of the chain
holds the light filtered with K_h at h_k = 2^k level-0 texels, normalised by the part of the
kernel the quad covers (the light is 0 outside it, and the mean is over the quad only):

    +---------------------------------------------------------------------------------+
    |  level 0:    RGB = L,  A = 1                                                    |
    |  level k>=1: RGB(x) = sum_t F_k(x, t) L_t,   A(x) = sum_t F_k(x, t) c_t          |
    |  F_k(x, t) = the form factor of block t (a square of B_k = max(1, 2^(k-3))       |
    |              level-0 texels) seen from h_k = 2^k texels above x (level k's texel |
    |              centre); L_t, c_t the block's mean light and covered fraction       |
    |  fetch:      L ~ RGB / A, trilinear, clamp to edge                               |
    +---------------------------------------------------------------------------------+

A is the filtered coverage: RGB/A is the light's kernel-weighted mean over the quad at any
point, inside the quad or near its edge, so the chain needs no border: the texture covers
the quad (uv 0..1, v along vertex 0 -> 3) and a fetch outside clamps to the edge texel
(tests: a margin of half the quad around it changed the errors by less than their spread).
Texels are taken as square on the light; a level's kernel is isotropic in them. Every level
has the size of a MIP level (max(1, n >> k)); the form factor of a square [x0, x1] x [y0, y1]
below a point at height h is G(x1, y1) - G(x0, y1) - G(x1, y0) + G(x0, y0) with

    +---------------------------------------------------------------------------------+
    |  G(x, y) = 1/(2 pi) [ X/sqrt(1+X^2) atan(Y/sqrt(1+X^2))                         |
    |                       + Y/sqrt(1+Y^2) atan(X/sqrt(1+Y^2)) ],  X = x/h, Y = y/h  |
    +---------------------------------------------------------------------------------+

(the corner form factor of a rectangle parallel to the surface). The sums run over the blocks
within 256 h_k of x (K_h's share of the plane beyond is h^2/(h^2 + (256 h)^2) = 1.5e-5): one
FFT convolution per channel on the grid of block corners, then Catmull-Rom at the texel
centres (on the corners exactly when the size is divisible by 2^k).
"""
import math

import numpy as np

from ..errors import LightTextureError, UsageError

MAX_SIZE = 4096                 # texels a side of an input
FILTER = ("level 0: the light's linear RGB, A = 1; level k >= 1: RGB = sum_t F_k(t) L_t, "
          "A = sum_t F_k(t) c_t over blocks t of max(1, 2^(k-3)) level-0 texels within 256 h_k "
          "(mean light L_t, covered fraction c_t), F_k(t) = the form factor of block t seen from the height "
          "h_k = 2^k level-0 texels above the level-k texel centre (a clamped cosine's footprint "
          "on the light's plane); the light is 0 outside the quad")
WIDTHS = "h_k = 2^k level-0 texels (k >= 1); level 0 unfiltered"
BORDER = ("none: A is the filtered coverage, so RGB/A is the light's mean over the quad at any "
          "point; fetch RGB/A with trilinear filtering, clamp to edge")
LOOKUP = ("in the LTC's space (M^-1 applied to the quad): the point of the quad's plane nearest "
          "the eye at uv (inverse bilinear, u along vertex 0 -> 1, v along 0 -> 3); "
          "s = sqrt(W H) d / sqrt(area) (d the plane's distance, W x H level 0's texels); "
          "lod = s/2 for s < 2, log2(s) above")


def level_count(height, width):
    """The whole chain's length: one level per halving down to 1 x 1."""
    return 1 + int(math.floor(math.log2(max(height, width))))


def corner_form_factor(x, y, h):
    """G(x, y) of the module docstring (arrays broadcast)."""
    X, Y = x / h, y / h
    sx, sy = np.sqrt(1.0 + X * X), np.sqrt(1.0 + Y * Y)
    return (X / sx * np.arctan(Y / sx) + Y / sy * np.arctan(X / sy)) / (2.0 * math.pi)


def block_width(k):
    return 1 << max(0, k - 3)


def _fast_length(n):
    """The smallest 2^a 3^b 5^c >= n (an FFT length numpy's pocketfft does quickly)."""
    best = 1 << max(0, int(math.ceil(math.log2(max(n, 1)))))
    p3 = 1
    while p3 < best:
        p35 = p3
        while p35 < best:
            m = p35
            while m < n:
                m *= 2
            best = min(best, m)
            p35 *= 5
        p3 *= 3
    return best


def _block_means(light, block):
    """(nby, nbx, 4): per block of block x block texels, the mean of (L, 1) over the block's
    area, the light 0 beyond the image."""
    h, w = light.shape[:2]
    nby, nbx = -(-h // block), -(-w // block)
    padded = np.zeros((nby * block, nbx * block, 4), np.float32 if block == 1 else np.float64)
    padded[:h, :w, :3] = light
    padded[:h, :w, 3] = 1.0
    return padded.reshape(nby, block, nbx, block, 4).mean(axis=(1, 3))


PAD = 2              # field corners computed beyond the blocks, for the cubic
REACH = 256          # the kernel's reach: 256 h (beyond it, K_h's share of the plane is 1.5e-5)
LARGE = 4096 ** 2    # FFTs of more points are done in float32 (memory)


def _offsets(nb, block, h):
    """(lowest, highest) corner - block offset the kernel reaches on an axis of nb blocks."""
    reach = int(math.ceil(REACH * h / block)) + 1
    return -min(nb - 1 + PAD, reach), min(nb + PAD, reach)


def _kernel_spectrum(block, h, offsets, shape, phase, dtype):
    """rfft2 of the circular kernel Kc[(a - i) mod P] = F(block i seen from corner a + phase)
    for a - i in offsets[axis] (the (lo, hi) of each axis)."""
    edges = [(np.arange(-hi, -lo + 2) - f) * float(block) for (lo, hi), f in zip(offsets, phase)]
    iy, ix = ((-np.arange(-hi, -lo + 1)) % p for (lo, hi), p in zip(offsets, shape))
    kernel = np.zeros(shape, dtype)
    below = corner_form_factor(edges[1], edges[0][0], h)
    for start in range(0, len(iy), 256):                 # rows of cells, in bands (memory)
        G = corner_form_factor(edges[1][None, :], edges[0][start + 1:start + 257, None], h)
        G = np.concatenate([below[None, :], G])
        kernel[iy[start:start + 256][:, None], ix[None, :]] = G[1:, 1:] - G[:-1, 1:] - G[1:, :-1] + G[:-1, :-1]
        below = G[-1]
    return np.fft.rfft2(kernel)


def _catmull_rom(t):
    t2, t3 = t * t, t * t * t
    return np.stack([-0.5 * t3 + t2 - 0.5 * t, 1.5 * t3 - 2.5 * t2 + 1.0,
                     -1.5 * t3 + 2.0 * t2 + 0.5 * t, 0.5 * t3 - 0.5 * t2], axis=-1)


def _filtered_level(light, k, height, width):
    """Level k (height >> k, width >> k, 4): the sums of the module docstring on the grid of
    block corners (one FFT convolution per channel; refined 4 times at level 1, twice at
    level 2, along an axis whose texel centres miss the grid: a size not divisible by 2^k),
    then Catmull-Rom at the texel centres (exact on the grid)."""
    block, h = block_width(k), float(1 << k)
    means = _block_means(light, block)
    nb = means.shape[:2]
    offsets = [_offsets(n, block, h) for n in nb]
    shape = tuple(_fast_length(max(hi + PAD + n, n + PAD - lo + 1)) for n, (lo, hi) in zip(nb, offsets))
    dtype = np.float32 if shape[0] * shape[1] > LARGE else np.float64
    hk, wk = max(1, height >> k), max(1, width >> k)
    centres = [(np.arange(n) + 0.5) * (size / n) / block for n, size in ((hk, height), (wk, width))]
    refine = [{1: 4, 2: 2}.get(k, 1) if np.any(c % 1) else 1 for c in centres]
    rows, cols = (np.arange(-PAD, n + PAD + 1) for n in nb)
    field = np.zeros(((len(rows) - 1) * refine[0] + 1, (len(cols) - 1) * refine[1] + 1, 4), dtype)
    phases = [(py / refine[0], px / refine[1]) for py in range(refine[0]) for px in range(refine[1])]
    kernels = {}
    for c in range(4):                   # a channel at a time: one spectrum in memory
        spectrum = np.fft.rfft2(means[..., c].astype(dtype), s=shape)
        for (fy, fx) in phases:
            if (fy, fx) not in kernels or len(phases) > 1:
                kernels = {(fy, fx): _kernel_spectrum(block, h, offsets, shape, (fy, fx), dtype)}
            values = np.fft.irfft2(spectrum * kernels[fy, fx], s=shape)
            target = field[int(round(fy * refine[0]))::refine[0], int(round(fx * refine[1]))::refine[1]]
            target[..., c] = values[np.ix_(rows % shape[0], cols % shape[1])][:target.shape[0], :target.shape[1]]
            del values
        del spectrum
    (y0, wy), (x0, wx) = ((np.floor(c * r).astype(np.int64), _catmull_rom(c * r - np.floor(c * r)))
                          for c, r in zip(centres, refine))
    out = np.zeros((hk, wk, 4))
    for a in range(4):
        for b in range(4):
            taps = field[np.ix_(y0 + a - 1 + PAD * refine[0], x0 + b - 1 + PAD * refine[1])]
            out += wy[:, a, None, None] * wx[None, :, b, None] * taps
    return out.astype(np.float32)


def prefilter_light(light, levels=None):
    """The chain [(h >> k, w >> k, 4) float32, ...] of a light's linear RGB (h, w, 3): level
    0 the light with A = 1, then the boxed normalised convolutions (module docstring)."""
    light = np.ascontiguousarray(light, np.float32)
    height, width = light.shape[:2]
    full = level_count(height, width)
    levels = full if levels is None else levels
    out = [np.concatenate([light, np.ones((height, width, 1), np.float32)], axis=2)]
    for k in range(1, levels):
        out.append(_filtered_level(light, k, height, width))
    return out


def check_light(pixels, source="the light texture"):
    """The linear RGB (h, w, 3) of an image array (h, w, C >= 3, or C = 1 grey), or
    LightTextureError naming what is wrong."""
    pixels = np.asarray(pixels)
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    if pixels.ndim != 3 or pixels.shape[2] not in (1, 3, 4) or 0 in pixels.shape:
        raise LightTextureError(f"{source}: a light texture is an image (height, width, 1, 3 or 4 "
                                f"channels), not an array of shape {pixels.shape}")
    height, width = pixels.shape[:2]
    if max(height, width) > MAX_SIZE:
        raise LightTextureError(f"{source}: {width} x {height} texels; a light texture has at most "
                                f"{MAX_SIZE} a side (resize it first)")
    rgb = np.repeat(pixels, 3, axis=2) if pixels.shape[2] == 1 else pixels[..., :3]
    rgb = np.asarray(rgb, np.float64)
    bad = ~np.isfinite(rgb)
    if bad.any():
        count = int(bad.any(axis=2).sum())
        raise LightTextureError(f"{source}: {count} texel{'s' if count > 1 else ''} with NaN or Inf; "
                                "a light's radiance must be finite (fix the image)")
    negative = (rgb < 0).any(axis=2)
    if negative.any():
        count = int(negative.sum())
        raise LightTextureError(f"{source}: {count} negative texel{'s' if count > 1 else ''}; a "
                                "light's radiance must be >= 0 (fix the image)")
    return rgb


def srgb_to_linear(encoded):
    """The sRGB transfer function undone (IEC 61966-2-1), for 8- and 16-bit image files."""
    encoded = np.asarray(encoded, np.float64)
    return np.where(encoded <= 0.04045, encoded / 12.92, ((encoded + 0.055) / 1.055) ** 2.4)


def light_chain(rgb, levels=None):
    """The chain of a checked light (check_light), `levels` of it (default: down to 1 x 1)."""
    full = level_count(*rgb.shape[:2])
    if levels is not None and not 1 <= int(levels) <= full:
        raise UsageError(f"--levels {levels}: a {rgb.shape[1]} x {rgb.shape[0]} light texture has "
                         f"1 to {full} levels")
    return prefilter_light(rgb, None if levels is None else int(levels))
