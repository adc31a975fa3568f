import numpy as np
import pytest

from envbake.sphere import geometry as g
from envbake.sphere.resample import Source, cube_pyramid, pad_pyramid, sample_cube, to_cube, to_latlong

from conftest import direction_coded


def test_latlong_to_cube_direction_coded():
    ll = direction_coded(g.latlong_directions(512, 256))
    faces = to_cube(Source("latlong", ll), 32)
    want = direction_coded(g.cube_directions(32))
    # area filtering of a linear function is exact up to the curvature of the footprint
    assert np.abs(faces - want).max() < 0.02
    assert np.sqrt(((faces - want) ** 2).mean()) < 0.003


def test_cube_to_latlong_direction_coded():
    faces = direction_coded(g.cube_directions(64))
    ll = to_latlong(Source("cube", faces), 128)
    want = direction_coded(g.latlong_directions(128, 64))
    assert np.abs(ll - want).max() < 0.02


def test_latlong_cube_latlong_smooth_within_1pct_rms():
    d = g.latlong_directions(256, 128)
    smooth = (1.0 + 0.5 * d[..., :1] * d[..., 1:2] + 0.3 * np.cos(3 * d[..., 2:3])
              + 0.2 * d).astype(np.float32)
    back = to_latlong(Source("cube", to_cube(Source("latlong", smooth), 64)), 256)
    rms = np.sqrt(((back - smooth) ** 2).mean()) / np.sqrt((smooth ** 2).mean())
    assert rms < 0.01


def _energy_cube(faces):
    return (faces * g.cube_solid_angles(faces.shape[1])[None, :, :, None]).sum(axis=(0, 1, 2))


def _energy_latlong(img):
    h, w = img.shape[:2]
    return (img * g.latlong_solid_angles(w, h)[:, None, None]).sum(axis=(0, 1))


@pytest.mark.parametrize("size", [16, 32, 64])
def test_shrinking_keeps_the_energy_of_a_one_texel_sun(size):
    img = np.full((256, 512, 3), 0.1, np.float32)
    for row, col in [(60, 300), (61, 17), (128, 255)]:
        img[row, col] = 50000.0
    faces = to_cube(Source("latlong", img), size)
    np.testing.assert_allclose(_energy_cube(faces), _energy_latlong(img), rtol=0.03)


def test_cube_pyramid_keeps_energy_exactly():
    rng = np.random.default_rng(3)
    faces = rng.uniform(0, 1, (6, 16, 16, 3)).astype(np.float32)
    levels = cube_pyramid(faces)
    assert [lv.shape[1] for lv in levels] == [16, 8, 4, 2, 1]
    for lv in levels[1:]:
        np.testing.assert_allclose(_energy_cube(lv), _energy_cube(faces), rtol=1e-5)


def test_cube_sampling_is_continuous_across_edges_and_corners():
    n = 16
    faces = direction_coded(g.cube_directions(n))
    pyr, offsets, sizes = pad_pyramid([faces])
    step_inside = 0.5 * 2.0 / n * 0.5          # a texel step of 0.5 + 0.5 w, roughly
    for face in range(6):
        for sc, tc in [(1.0, 0.3), (-1.0, -0.6), (0.2, 1.0), (0.7, -1.0), (1.0, 1.0), (-1, 0.97)]:
            d = np.array(g.face_direction(face, sc, tc))
            want = direction_coded(d)
            for other in np.eye(3):
                a = np.array(sample_cube(pyr, offsets, sizes, 0, *(d + 1e-7 * other)))
                b = np.array(sample_cube(pyr, offsets, sizes, 0, *(d - 1e-7 * other)))
                assert np.abs(a - b).max() < 0.2 * step_inside   # corners included
                assert np.abs(a - want).max() < 0.5 * step_inside


def test_constant_environment_stays_constant():
    faces = to_cube(Source("latlong", np.full((64, 128, 3), 2.5, np.float32)), 16)
    np.testing.assert_allclose(faces, 2.5, rtol=1e-6)
    np.testing.assert_allclose(to_latlong(Source("cube", faces), 64), 2.5, rtol=1e-6)
