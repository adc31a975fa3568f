"""Phong over polygons (Arvo 1995): envbake.phong_polygon against adaptive cubature
(tests/naive.py), Lambert's form factor at exponent 0, closed forms at exponents up to 10,000."""
import math

import numpy as np
import pytest

import envbake
import naive

EXPONENTS = (1, 2, 3, 8, 31, 100, 400)


def _axes(seed=9):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=3), rng.normal(size=3)
    a /= np.linalg.norm(a)
    b = b - 0.5 * (b @ a) * a           # the normal within ~70 degrees of the axis
    return a, b / np.linalg.norm(b)


def _quads(count, seed=5, spread=1.0):
    """Random convex planar quads around the eye, centred within about `spread` radians of
    the axis of _axes: a rectangle of random size, turned and placed at random; the larger
    ones cross the horizon of the normal, of the axis or both."""
    rng = np.random.default_rng(seed)
    a, _ = _axes()
    quads = []
    for _ in range(count):
        centre = a + spread * rng.normal(size=3) / 2
        centre = centre / np.linalg.norm(centre) * rng.uniform(0.8, 3.0)
        u = np.cross(centre, rng.normal(size=3))
        u /= np.linalg.norm(u)
        v = np.cross(centre / np.linalg.norm(centre), u)
        h, k = rng.uniform(0.1, 2.5, 2)
        quads.append(np.array([centre - h * u - k * v, centre + h * u - k * v,
                               centre + h * u + k * v, centre - h * u + k * v]))
    return quads


def _wide(a, b):
    """Two large quads on planes tilted from the axis, holding its lobe and reaching past the
    horizons of the axis and of the normal."""
    out = []
    for tilt in (0.5, 1.1):
        w = np.cross(a, b)
        w /= np.linalg.norm(w)
        plane = math.cos(tilt) * a + math.sin(tilt) * np.cross(w, a)
        u = np.cross(plane, w)
        centre = a / (a @ plane)                    # the axis meets the plane here
        out.append(np.array([centre + s * 6 * u + t * 6 * w for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1))]))
    return out


def test_exponent_zero_with_a_normal_is_lambert():
    a, b = _axes()
    for quad in _quads(40):
        got = envbake.phong_polygon(quad, a, 0, normal=b)
        assert got == pytest.approx(math.pi * envbake.polygon_irradiance(b, quad), rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("exponent", EXPONENTS)
def test_axial_and_double_axis_moments_match_cubature(exponent):
    """Random quads near the lobe, many crossing a horizon, both windings: relative error
    <= 1e-6 of each value (or of 1e-9 of the lobe's whole integral, 2 pi / (n + 1))."""
    a, b = _axes()
    crossed = {"axis": 0, "normal": 0}
    scale = 2 * math.pi / (exponent + 1)
    spread = min(1.0, 3.0 / math.sqrt(exponent))         # the lobe narrows as 1/sqrt(n)
    for quad in _quads(10, seed=exponent, spread=spread) + _wide(a, b):
        for normal in (None, b):
            want = naive.phong_cubature(quad, a, exponent, normal)
            assert want > 1e-6 * scale or normal is not None
            for winding in (quad, quad[::-1]):
                got = envbake.phong_polygon(winding, a, exponent, normal=normal)
                assert got == pytest.approx(want, rel=1e-6, abs=1e-9 * scale), (exponent, normal)
        for name, axis in (("axis", a), ("normal", b)):
            d = quad @ axis
            crossed[name] += d.min() < 0 < d.max()
    assert crossed["axis"] >= 1 and crossed["normal"] >= 1, crossed     # the clipping is exercised


@pytest.mark.parametrize("exponent", [1000, 5000, 10000])
def test_high_exponents_are_stable(exponent):
    """A light filling the hemisphere of the axis: 2 pi/(n + 1), and 2 pi/(n + 2) with the
    cosine of the same axis, to 1e-9 (the recurrences lose nothing at high n); the normalised
    lobe of phong_shade sums to 1."""
    huge = np.array([[1e6, 1e6, 1], [-1e6, 1e6, 1], [-1e6, -1e6, 1], [1e6, -1e6, 1]], float)
    z = np.array([0.0, 0.0, 1.0])
    assert envbake.phong_polygon(huge, z, exponent) == pytest.approx(2 * math.pi / (exponent + 1), rel=1e-9)
    assert envbake.phong_polygon(huge, z, exponent, normal=z) == pytest.approx(
        2 * math.pi / (exponent + 2), rel=1e-9)
    assert envbake.phong_shade(z, z, exponent, huge) == pytest.approx(1.0, rel=1e-9)


def test_a_high_exponent_lobe_against_cubature():
    """n = 2000 on a small light straddling the lobe's peak, off-centre."""
    quad = np.array([[-0.02, -0.03, 1], [0.05, -0.03, 1], [0.05, 0.04, 1], [-0.02, 0.04, 1]], float)
    a = np.array([0.01, 0.005, 1.0])
    want = naive.phong_cubature(quad, a, 2000)
    assert envbake.phong_polygon(quad, a, 2000) == pytest.approx(want, rel=1e-6)


def test_bad_exponents_are_refused():
    quad = _quads(1)[0]
    for bad in (-1, 2.5, 10001):
        with pytest.raises(ValueError):
            envbake.phong_polygon(quad, [0, 0, 1], bad)
