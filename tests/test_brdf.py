import math

import numpy as np
import pytest

from envbake.lighting.brdf import d_charlie, d_ggx, fresnel_schlick_weight, v_neubelt, v_smith_ggx_correlated

import naive


@pytest.mark.parametrize("alpha", [0.05, 0.3, 1.0])
def test_ggx_is_normalised_over_projected_area(alpha):
    # integral of D(h) (n.h) over the hemisphere = 2 pi integral D(mu) mu dmu = 1, with
    # mu = sqrt(1 - s^4) crowding the points near mu = 1, where the peak is
    s = (np.arange(40000) + 0.5) / 40000
    mu = np.sqrt(1 - s ** 4)
    jac = 4 * s ** 3 / (2 * mu)                       # |d mu / d s|
    total = 2 * math.pi * np.mean([d_ggx(m, alpha) * m * j for m, j in zip(mu, jac)])
    assert total == pytest.approx(1.0, rel=1e-3)
    assert d_ggx(0.7, alpha) == pytest.approx(naive.ggx_d(0.7, alpha))


def test_charlie_is_normalised():
    for alpha in (0.2, 0.6, 1.0):
        mu = (np.arange(4000) + 0.5) / 4000
        total = 2 * math.pi * np.mean([d_charlie(m, alpha) * m for m in mu])
        assert total == pytest.approx(1.0, rel=5e-3)


def test_visibility_and_fresnel_terms():
    NoV, NoL, a = 0.6, 0.3, 0.4
    a2 = a * a
    want = 0.5 / (NoL * math.sqrt(NoV ** 2 * (1 - a2) + a2) + NoV * math.sqrt(NoL ** 2 * (1 - a2) + a2))
    assert v_smith_ggx_correlated(NoV, NoL, a) == pytest.approx(want)
    # alpha -> 0: no masking, V -> 1 / (4 NoV NoL)
    assert v_smith_ggx_correlated(NoV, NoL, 1e-6) == pytest.approx(1 / (4 * NoV * NoL), rel=1e-6)
    assert fresnel_schlick_weight(1.0) == 0 and fresnel_schlick_weight(0.0) == 1
    assert fresnel_schlick_weight(0.5) == pytest.approx(0.5 ** 5)
    assert v_neubelt(1.0, 1.0) == pytest.approx(0.25)
