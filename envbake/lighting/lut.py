"""The split-sum BRDF LUT (Karis 2013, second factor), and the sheen term.

Column c: NoV = (c + .5)/N; row r: perceptual roughness (r + .5)/N, alpha = roughness^2.
With v = (sqrt(1 - NoV^2), 0, NoV), h sampled from GGX's visible normals (Heitz 2018; pdf of
l = G1(v) D / (4 NoV)) and l = reflect(-v, h), the estimator of the integral of
f_spec(l) (n.l) dl, f_spec = D G2 F / (4 NoV NoL), F = F0 (1 - Fc) + Fc, is

    +--------------------------------------------------------------+
    |  Gvis = G2 / G1(v) = V(NoV, NoL, a) 4 NoV NoL / G1(NoV)      |
    |  scale = 1/N sum (1 - Fc) Gvis     bias = 1/N sum Fc Gvis    |
    +--------------------------------------------------------------+

Every sample's Gvis lies in [0, 1], so scale + bias <= 1 holds exactly, and the variance is
far below sampling D(h)(n.h).

The multiscatter layout stores R = bias, G = scale + bias (Fdez-Aguera 2019). The cloth term
(B) is the Charlie distribution with Neubelt's visibility and no Fresnel, sampled uniformly:
1/N sum D V NoL 4 VoH 2 pi.
"""
import math

import numpy as np
from numba import njit

from .brdf import d_charlie, fresnel_schlick_weight, smith_correlated_term, v_neubelt
from ..config import LUT_SAMPLES, NJIT, NJIT_FAST
from ..errors import UsageError
from ..threads import for_rows
from ..sphere.sampling import fibonacci_lattice, hammersley, sample_uniform_hemisphere, smith_g1_ggx


def half_disc_points(samples):
    """Points (p1, p2, sqrt(1 - p1^2)) of the half disc p1 >= 0 from a Fibonacci lattice
    (deterministic): v lies in the xz plane, so the integrand is even in y and the half disc
    of visible normals with y >= 0 stands for the whole at twice the density. (Measured
    against tests/naive.py on 32 x 32 at 2048 samples, max error: this 4.0e-4, Hammersley on
    the whole disc 5.3e-4.)"""
    pts = np.empty((samples, 3))
    for i in range(samples):
        u1, u2 = fibonacci_lattice(i, samples)
        r = math.sqrt(u1)
        phi = math.pi * (u2 - 0.5)
        pts[i, 0] = r * math.cos(phi)
        pts[i, 1] = r * math.sin(phi)
        pts[i, 2] = math.sqrt(max(0.0, 1.0 - pts[i, 0] ** 2))
    return pts


@njit(**NJIT_FAST)
def dfg(NoV, alpha, disc):
    """(scale, bias) of the split sum at one (NoV, alpha), over the disc points: Heitz 2018's
    visible-normal warp (sampling.visible_normal_from_disc) with v = (sin, 0, NoV), its
    per-texel frame hoisted out of the loop."""
    vx = math.sqrt(1.0 - NoV * NoV)
    vz = NoV
    # view direction in the hemisphere configuration, and its frame (T1 = +y as v.y = 0)
    inv = 1.0 / math.sqrt(alpha * alpha * vx * vx + vz * vz)
    hx, hz = alpha * vx * inv, vz * inv
    t2x, t2z = -hz, hx                     # T2 = Vh x T1
    s = 0.5 * (1.0 + hz)
    inv_g1 = 1.0 / smith_g1_ggx(NoV, alpha)
    a2 = alpha * alpha
    lambda_v = smith_correlated_term(NoV, a2)
    a = 0.0
    b = 0.0
    samples = disc.shape[0]
    for i in range(samples):
        p1 = disc[i, 0]
        p2 = (1.0 - s) * disc[i, 2] + s * disc[i, 1]
        p3 = math.sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2))
        nx = p2 * t2x + p3 * hx
        ny = p1
        nz = p2 * t2z + p3 * hz
        ex, ey, ez = alpha * nx, alpha * ny, max(0.0, nz)
        inv = 1.0 / math.sqrt(ex * ex + ey * ey + ez * ez)
        hx_, hz_ = ex * inv, ez * inv
        VoH = vx * hx_ + vz * hz_
        NoL = 2.0 * VoH * hz_ - vz            # l = 2 (v.h) h - v
        if NoL > 0.0 and VoH > 0.0:
            # brdf.v_smith_ggx_correlated(NoV, NoL, alpha) with its NoV term hoisted
            vis = 0.5 / (NoL * lambda_v + NoV * smith_correlated_term(NoL, a2))
            g_vis = vis * 4.0 * NoV * NoL * inv_g1
            fc = fresnel_schlick_weight(VoH)
            a += (1.0 - fc) * g_vis
            b += fc * g_vis
    return a / samples, b / samples


@njit(**NJIT)
def dfg_charlie(NoV, alpha, samples):
    vx = math.sqrt(1.0 - NoV * NoV)
    vz = NoV
    r = 0.0
    for i in range(samples):
        u1, u2 = hammersley(i, samples)
        hx, hy, hz = sample_uniform_hemisphere(u1, u2)
        VoH = vx * hx + vz * hz
        NoL = 2.0 * VoH * hz - vz
        if NoL > 0.0 and VoH > 0.0:
            r += d_charlie(hz, alpha) * v_neubelt(NoV, NoL) * NoL * VoH
    return r * 4.0 * 2.0 * math.pi / samples


@njit(**NJIT)
def _lut_rows(row0, row1, size, disc, multiscatter, out):
    """Rows row0 .. row1 - 1 of the LUT's (scale, bias), or the multiscatter layout."""
    for r in range(row0, row1):
        roughness = (r + 0.5) / size
        alpha = roughness * roughness
        for c in range(size):
            NoV = (c + 0.5) / size
            scale, bias = dfg(NoV, alpha, disc)
            if multiscatter:
                out[r, c, 0] = bias
                out[r, c, 1] = scale + bias
            else:
                out[r, c, 0] = scale
                out[r, c, 1] = bias


@njit(**NJIT)
def _charlie_rows(row0, row1, size, samples, out):
    """Rows row0 .. row1 - 1 of the LUT's cloth channel (2)."""
    for r in range(row0, row1):
        roughness = (r + 0.5) / size
        alpha = roughness * roughness
        for c in range(size):
            out[r, c, 2] = dfg_charlie((c + 0.5) / size, alpha, samples)


def brdf_lut(size=128, samples=None, multiscatter=False, cloth=False):
    """(size, size, 2 or 3) float32; row 0 = smallest roughness, as stored in the file."""
    samples = LUT_SAMPLES if samples is None else samples
    if not 1 <= size <= 4096:
        raise UsageError(f"--size {size} is out of range 1..4096")
    if not 1 <= samples <= 1 << 20:
        raise UsageError(f"--samples {samples} is out of range 1..1048576")
    disc = half_disc_points(samples)
    out = np.empty((size, size, 3 if cloth else 2), np.float32)
    for_rows(_lut_rows, size, size, disc, bool(multiscatter), out)
    if cloth:
        for_rows(_charlie_rows, size, size, samples, out)
    return out


def multiscatter_layout(lut):
    """A single-scatter LUT (R = scale, G = bias, ...) in the multiscatter layout
    (R = bias, G = scale + bias; Fdez-Aguera 2019), its first two channels."""
    return np.stack([lut[..., 1], lut[..., 0] + lut[..., 1]], -1)
