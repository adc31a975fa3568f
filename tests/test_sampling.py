"""Warps come as triples (sample / pdf / inverse, as in pbrt's sampling_test): round trips and
chi-square goodness-of-fit against their pdfs."""
import math

import numpy as np
import pytest
from numba import njit

from envbake.sphere.sampling import (fibonacci_lattice, ggx_half_vector_pdf, hammersley,
                              invert_ggx_half_vector, radical_inverse2, sample_ggx_half_vector,
                              sample_ggx_visible_normal, sample_uniform_hemisphere, smith_g1_ggx)

import naive


def test_radical_inverse_and_point_sets():
    assert [radical_inverse2(i) for i in range(5)] == [0.0, 0.5, 0.25, 0.75, 0.125]
    assert hammersley(3, 8) == (3.5 / 8, 0.75)
    u = np.array([fibonacci_lattice(i, 100) for i in range(100)])
    assert (u >= 0).all() and (u < 1).all() and len(np.unique(np.round(u[:, 1], 9))) == 100


@pytest.mark.parametrize("alpha", [0.05, 0.3, 1.0])
def test_ggx_half_vector_round_trip(alpha):
    for u1, u2 in np.random.default_rng(0).uniform(0.001, 0.999, (200, 2)):
        h = sample_ggx_half_vector(u1, u2, alpha)
        assert np.linalg.norm(h) == pytest.approx(1.0)
        assert invert_ggx_half_vector(*h, alpha) == pytest.approx((u1, u2), abs=1e-9)


@njit
def _many(kind, u, alpha, vx, vz):
    out = np.empty((u.shape[0], 3))
    for i in range(u.shape[0]):
        if kind == 0:
            out[i] = sample_ggx_half_vector(u[i, 0], u[i, 1], alpha)
        elif kind == 1:
            out[i] = sample_ggx_visible_normal(vx, 0.0, vz, u[i, 0], u[i, 1], alpha)
        else:
            out[i] = sample_uniform_hemisphere(u[i, 0], u[i, 1])
    return out


def _chi2(samples, pdf, bins_t=12, bins_p=8, sub=24):
    """Chi-square statistic of samples of the +z hemisphere in (cos theta, phi) bins against
    the solid-angle pdf, integrated per bin on a sub x sub midpoint grid; bins with fewer than
    5 expected samples are pooled (pbrt's approach)."""
    n = samples.shape[0]
    ct = np.clip(samples[:, 2], 0, 1)
    ph = np.mod(np.arctan2(samples[:, 1], samples[:, 0]), 2 * np.pi)
    observed, _, _ = np.histogram2d(ct, ph, [np.linspace(0, 1, bins_t + 1),
                                             np.linspace(0, 2 * np.pi, bins_p + 1)])
    expected = np.zeros_like(observed)
    for i in range(bins_t):
        for j in range(bins_p):
            c = (i + (np.arange(sub) + 0.5) / sub) / bins_t
            p = (j + (np.arange(sub) + 0.5) / sub) / bins_p * 2 * np.pi
            C, P = np.meshgrid(c, p, indexing="ij")
            S = np.sqrt(1 - C * C)
            d = np.stack([S * np.cos(P), S * np.sin(P), C], -1)
            # d(omega) = d(cos theta) d(phi)
            expected[i, j] = pdf(d).mean() * (1 / bins_t) * (2 * np.pi / bins_p) * n
    keep = expected >= 5
    o = np.append(observed[keep], observed[~keep].sum())
    e = np.append(expected[keep], expected[~keep].sum())
    if e[-1] < 5:
        o, e = o[:-1], e[:-1]
    return ((o - e) ** 2 / e).sum(), len(e) - 1


def _chi2_critical(dof):
    # Wilson-Hilferty approximation of the 99.9% quantile
    z = 3.09
    return dof * (1 - 2 / (9 * dof) + z * math.sqrt(2 / (9 * dof))) ** 3


@pytest.mark.parametrize("alpha", [0.2, 0.6, 1.0])
def test_ggx_half_vector_matches_its_pdf(alpha):
    u = np.random.default_rng(1).uniform(size=(100000, 2))
    s = _many(0, u, alpha, 0.0, 1.0)
    pdf = lambda d: np.array([ggx_half_vector_pdf(z, alpha) for z in d[..., 2].ravel()]).reshape(d.shape[:-1])  # noqa: E731
    chi2, dof = _chi2(s, pdf)
    assert chi2 < _chi2_critical(dof)


@pytest.mark.parametrize("alpha,NoV", [(0.3, 0.5), (0.8, 0.9), (0.5, 0.15)])
def test_visible_normals_match_their_pdf(alpha, NoV):
    vx, vz = math.sqrt(1 - NoV * NoV), NoV
    u = np.random.default_rng(2).uniform(size=(100000, 2))
    s = _many(1, u, alpha, vx, vz)
    g1 = smith_g1_ggx(NoV, alpha)

    def pdf(d):      # G1(v) max(0, v.h) D(h) / (n.v)
        VoH = np.maximum(d[..., 0] * vx + d[..., 2] * vz, 0)
        return g1 * VoH * naive.ggx_d(d[..., 2], alpha) / NoV
    chi2, dof = _chi2(s, pdf)
    assert chi2 < _chi2_critical(dof)


def test_uniform_hemisphere_matches_its_pdf():
    u = np.random.default_rng(3).uniform(size=(50000, 2))
    chi2, dof = _chi2(_many(2, u, 1.0, 0.0, 1.0), lambda d: np.full(d.shape[:-1], 1 / (2 * np.pi)))
    assert chi2 < _chi2_critical(dof)


def test_chi2_detects_a_wrong_pdf():
    u = np.random.default_rng(4).uniform(size=(50000, 2))
    s = _many(0, u, 0.3, 0.0, 1.0)
    pdf = lambda d: np.array([ggx_half_vector_pdf(z, 0.45) for z in d[..., 2].ravel()]).reshape(d.shape[:-1])  # noqa: E731
    chi2, dof = _chi2(s, pdf)
    assert chi2 > _chi2_critical(dof)
