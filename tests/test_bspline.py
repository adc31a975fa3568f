"""The quadratic B-spline cube pyramid (pass 1 of fast filtering, envbake/sphere/bspline.py):
a constant map stays constant at every level (furnace); interior texels follow the formula as
written out here with solid angles integrated numerically (tests/naive.py); edge texels take
their outer mask column from the neighbouring face; the impulse response is exact: it
reproduces every pyramid texel, edge and corner texels included."""
import numpy as np
import pytest

from envbake.sphere import bspline
from naive import numeric_cube_solid_angles


def test_a_constant_map_stays_constant_at_every_level():
    levels = bspline.pyramid(np.full((6, 32, 32, 3), 2.5, np.float32), 6)
    assert [lv.shape[1] for lv in levels] == [32, 16, 8, 4, 2, 1]
    for lv in levels:
        assert np.abs(lv - 2.5).max() < 1e-5


def _plane_solid_angle(x0, x1, y0, y1, sub=64):
    """Solid angle of the rectangle [x0, x1] x [y0, y1] of the plane z = 1 (midpoint rule)."""
    x = x0 + (np.arange(sub) + 0.5) * (x1 - x0) / sub
    y = y0 + (np.arange(sub) + 0.5) * (y1 - y0) / sub
    s, t = np.meshgrid(x, y)
    return float((1 / (1 + s * s + t * t) ** 1.5).sum() * (x1 - x0) * (y1 - y0) / sub ** 2)


@pytest.mark.parametrize("j", [2, 5])
def test_edge_texels_filter_across_the_cube_edge(j):
    """A coarse texel on a face's edge takes its outer mask column from the neighbouring face:
    that face's share of its impulse response is the column's share of the mask weights (a
    clamped border would give 0)."""
    n = 16
    r = bspline.impulse_response(n, 1, 0, 0, j)
    mask = np.array([1, 3, 3, 1]) / 8
    w = np.array([[mask[a] * mask[b] * _plane_solid_angle(2 * (2 * 0 - 1 + a) / n - 1, 2 * (2 * 0 + a) / n - 1,
                                                          2 * (2 * j - 1 + b) / n - 1, 2 * (2 * j + b) / n - 1)
                   for a in range(4)] for b in range(4)])
    outside = w[:, 0].sum() / w.sum()
    assert outside > 0.05
    assert abs(r[1:].sum() - outside) < 1e-4 and abs(r[0].sum() + r[1:].sum() - 1) < 1e-9


def test_interior_texels_follow_the_formula():
    rng = np.random.default_rng(3)
    n = 16
    fine = rng.random((6, n, n, 3)).astype(np.float32)
    coarse = bspline.downsample(fine)
    omega = numeric_cube_solid_angles(n)
    mask = np.array([1, 3, 3, 1]) / 8
    for face, j, i in ((0, 3, 4), (2, 5, 5), (5, 1, 6)):
        w = np.outer(mask, mask) * omega[2 * j - 1:2 * j + 3, 2 * i - 1:2 * i + 3]
        want = (w[..., None] * fine[face, 2 * j - 1:2 * j + 3, 2 * i - 1:2 * i + 3]).sum((0, 1)) / w.sum()
        assert np.allclose(coarse[face, j, i], want, rtol=1e-4)


@pytest.mark.parametrize("level, face, j, i", [(1, 0, 3, 4), (2, 1, 0, 0), (2, 4, 3, 0), (3, 2, 1, 1)])
def test_the_impulse_response_is_exact(level, face, j, i):
    rng = np.random.default_rng(level + 7 * face)
    n = 16
    level0 = rng.random((6, n, n, 3)).astype(np.float32)
    levels = bspline.pyramid(level0, 4)
    r = bspline.impulse_response(n, level, face, i, j)
    assert r.shape == (6, n, n) and r.min() >= 0 and abs(r.sum() - 1) < 1e-9
    got = (r[..., None] * level0).sum((0, 1, 2))
    assert np.allclose(got, levels[level][face, j, i], rtol=1e-5)


def test_the_pyramid_commutes_with_the_symmetries_of_the_cube():
    """Built from a cube read through any of the 48 symmetries, every level is the pyramid of
    the cube read through that symmetry (borders and corners included): what lets fast
    filtering fit its taps on 1/48 of the sphere."""
    from envbake.sphere.symmetry import cube_symmetries, read_through
    rng = np.random.default_rng(5)
    level0 = rng.random((6, 16, 16, 3)).astype(np.float32)
    levels = bspline.pyramid(level0, 5)
    for s in cube_symmetries()[1::5]:
        turned = bspline.pyramid(read_through(level0, s), 5)
        for lv, t in zip(levels, turned):
            assert np.allclose(read_through(lv, s), t, rtol=1e-5, atol=1e-6)
