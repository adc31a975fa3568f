import math

import numpy as np
import pytest

from envbake.sphere import geometry as g

import naive


@pytest.mark.parametrize("n", [1, 4, 7])
def test_cube_directions_match_spec_table(n):
    np.testing.assert_allclose(g.cube_directions(n), naive.spec_cube_directions(n), atol=1e-12)


def test_face_direction_kernel_matches_table():
    for face in range(6):
        for sc, tc in [(-0.7, 0.3), (0.0, 0.0), (0.9, -0.95)]:
            want = naive.spec_face_direction(face, np.array(sc), np.array(tc))
            np.testing.assert_allclose(g.face_direction(face, sc, tc), want, atol=1e-12)


def test_direction_to_face_inverts_face_direction():
    rng = np.random.default_rng(1)
    for face in range(6):
        for sc, tc in rng.uniform(-0.999, 0.999, (50, 2)):
            d = g.face_direction(face, sc, tc)
            f2, s2, t2 = g.direction_to_face(*d)
            assert f2 == face
            assert s2 == pytest.approx(sc, abs=1e-12) and t2 == pytest.approx(tc, abs=1e-12)
    d = rng.normal(size=(1000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    faces, sc, tc = g.directions_to_face(d)
    for k in range(0, 1000, 37):
        f, s, t = g.direction_to_face(*d[k])
        assert (f, s, t) == pytest.approx((faces[k], sc[k], tc[k]), abs=1e-12)


def test_latlong_landmarks():
    # image centre looks down -Z, u = .75 looks down +X, row 0 is the top (+Y)
    np.testing.assert_allclose(g.latlong_direction(0.5, 0.5), (0, 0, -1), atol=1e-12)
    np.testing.assert_allclose(g.latlong_direction(0.75, 0.5), (1, 0, 0), atol=1e-12)
    np.testing.assert_allclose(g.latlong_direction(0.25, 0.5), (-1, 0, 0), atol=1e-12)
    np.testing.assert_allclose(g.latlong_direction(0.3, 0.0), (0, 1, 0), atol=1e-12)
    u, v = g.direction_to_latlong(0.0, 0.0, 1.0)
    assert v == pytest.approx(0.5) and u in (pytest.approx(0.0), pytest.approx(1.0))


def test_latlong_round_trip():
    d = g.latlong_directions(64, 32)
    u, v = g.directions_to_latlong(d)
    np.testing.assert_allclose(u, ((np.arange(64) + 0.5) / 64)[None, :].repeat(32, 0), atol=1e-12)
    np.testing.assert_allclose(v, ((np.arange(32) + 0.5) / 32)[:, None].repeat(64, 1), atol=1e-12)
    for x, y, z in d.reshape(-1, 3)[::53]:
        assert g.latlong_direction(*g.direction_to_latlong(x, y, z)) == pytest.approx((x, y, z), abs=1e-12)


@pytest.mark.parametrize("n", [1, 2, 5, 64])
def test_cube_solid_angles_sum_to_4pi_and_match_integration(n):
    omega = g.cube_solid_angles(n)
    assert 6 * omega.sum() == pytest.approx(4 * math.pi, rel=1e-12)
    np.testing.assert_allclose(omega, naive.numeric_cube_solid_angles(n), rtol=1e-3)


def test_latlong_solid_angles_sum_to_4pi():
    omega = g.latlong_solid_angles(64, 32)
    assert omega.sum() * 64 == pytest.approx(4 * math.pi, rel=1e-12)
