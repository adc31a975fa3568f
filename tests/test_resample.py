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


# --------------------------------------------------------------------------- exact area averages

def _all_texels(n):
    face, j, i = (a.ravel() for a in np.meshgrid(np.arange(6), np.arange(n), np.arange(n), indexing="ij"))
    edges = 2 * np.arange(n + 1) / n - 1
    return face, edges[i], edges[i + 1], edges[j], edges[j + 1], i, j


def _brute_overlap(width, height, phase, face, s0, s1, t0, t1, sub, bilinear=False):
    """What one cube texel takes from each latlong texel, by sub x sub sub-samples (nearest, or
    bilinear taps): (width * height,) solid angles."""
    off = (np.arange(sub) + 0.5) / sub
    s, t = np.meshgrid(s0 + (s1 - s0) * off, t0 + (t1 - t0) * off)
    axis, s_axis, t_axis = g.FACE_BASIS[face]
    d = axis + s[..., None] * s_axis + t[..., None] * t_axis
    area = (s1 - s0) * (t1 - t0) / sub ** 2 / np.linalg.norm(d, axis=-1) ** 3
    u, v = g.directions_to_latlong(d / np.linalg.norm(d, axis=-1, keepdims=True))
    u = ((2 * u - 1) * np.pi - phase) / (2 * np.pi) % 1.0     # column edges from phi = phase
    out = np.zeros(width * height)
    if not bilinear:
        c = np.minimum((u * width).astype(int), width - 1)
        r = np.minimum((v * height).astype(int), height - 1)
        np.add.at(out, r * width + c, area)
        return out
    fx, fy = u * width - 0.5, np.clip(v * height - 0.5, 0, height - 1)
    x0 = np.floor(fx).astype(int)
    ax = fx - x0
    y0 = np.minimum(fy.astype(int), height - 2)
    ay = fy - y0
    for dy, dx, w in ((0, 0, (1 - ax) * (1 - ay)), (0, 1, ax * (1 - ay)), (1, 0, (1 - ax) * ay), (1, 1, ax * ay)):
        np.add.at(out, (y0 + dy) * width + (x0 + dx) % width, area * w)
    return out


@pytest.mark.parametrize("width,n,phase", [(32, 4, -np.pi), (32, 5, -np.pi), (36, 4, -np.pi + 0.37)])
def test_box_overlaps_are_exact(width, n, phase):
    """overlap.box_weights: each cube texel's overlaps sum to its exact solid angle, each latlong
    texel's (over the whole cube) to its own, and each overlap matches 300 x 300 sub-samples."""
    from envbake.sphere import overlap
    face, s0, s1, t0, t1, i, j = _all_texels(n)
    texel, rows, cols, w = overlap.box_weights(width, width // 2, phase, face, s0, s1, t0, t1)
    np.testing.assert_allclose(np.bincount(texel, w, minlength=6 * n * n),
                               g.cube_solid_angles(n)[j, i], rtol=1e-12)
    np.testing.assert_allclose(np.bincount(rows * width + cols, w, minlength=width * width // 2),
                               np.repeat(g.latlong_solid_angles(width, width // 2), width), rtol=1e-11)
    for k in np.random.default_rng(1).choice(6 * n * n, 12, replace=False):
        got = np.bincount((rows * width + cols)[texel == k], w[texel == k], minlength=width * width // 2)
        want = _brute_overlap(width, width // 2, phase, face[k], s0[k], s1[k], t0[k], t1[k], 300)
        assert np.abs(got - want).max() < 2e-3 * g.cube_solid_angles(n)[j[k], i[k]]


def test_bilinear_weights_integrate_the_interpolant():
    """overlap.bilinear_weights against 300 x 300 bilinear sub-samples, and a texel's weights sum
    to its solid angle (the tents sum to one)."""
    from envbake.sphere import overlap
    width, n = 16, 8
    face, s0, s1, t0, t1, i, j = _all_texels(n)
    texel, rows, cols, w = overlap.bilinear_weights(width, width // 2, -np.pi, face, s0, s1, t0, t1)
    np.testing.assert_allclose(np.bincount(texel, w, minlength=6 * n * n),
                               g.cube_solid_angles(n)[j, i], rtol=1e-4)
    for k in np.random.default_rng(2).choice(6 * n * n, 12, replace=False):
        got = np.bincount((rows * width + cols)[texel == k], w[texel == k], minlength=width * width // 2)
        want = _brute_overlap(width, width // 2, -np.pi, face[k], s0[k], s1[k], t0[k], t1[k], 300,
                              bilinear=True)
        assert np.abs(got - want).max() < 3e-4 * g.cube_solid_angles(n)[j[k], i[k]]


@pytest.mark.parametrize("width,n,lattice,frame", [
    (64, 8, "gl", (0, "y", None)), (64, 8, "exr", (0, "y", None)), (64, 8, "gl", (90, "z", "x")),
    (64, 7, "gl", (37, "y", None)), (62, 8, "gl", (0, "y", None)), (16, 8, "exr", (20, "z", None))])
def test_symmetries_give_what_every_texel_computed_alone_would(width, n, lattice, frame):
    """to_cube applies the weights of one texel per orbit of the shared symmetries (and the
    frame as a relabelling plus a phase): the same as every texel's own weights, to float
    rounding, for both readings, odd faces, OpenEXR's lattice, turns that break the symmetry."""
    import math
    from envbake.sphere import overlap, resample as rs
    from envbake.sphere.frames import frame_matrix
    img = np.random.default_rng(0).uniform(0.5, 1.5, (width // 2, width, 3)).astype(np.float32)
    f = frame_matrix(*frame)
    got = to_cube(Source("latlong", img, "gl", f), n, lattice)
    permutation, theta = rs.latlong_frame(f)
    edges = rs.lattice_edges(n, lattice)
    face, j, i = (a.ravel() for a in np.meshgrid(np.arange(6), np.arange(n), np.arange(n), indexing="ij"))
    build = overlap.box_weights if width * width // 2 >= 6 * n * n else overlap.bilinear_weights
    texel, rows, cols, w = build(width, width // 2, -math.pi - theta, face, edges[i], edges[i + 1],
                                 edges[j], edges[j + 1])
    total = np.zeros((6 * n * n, 3))
    np.add.at(total, texel, w[:, None] * img[rows, cols])
    mean = (total / np.bincount(texel, w, minlength=6 * n * n)[:, None]).reshape(6, n, n, 3)
    want = rs.to_gl_orientation(rs.relabel(mean, permutation), lattice)
    np.testing.assert_allclose(got, want, rtol=3e-7, atol=1e-7)


def test_frames_relabel_exactly():
    """A cube under --up z --mirror x (a symmetry of the cube) is its own texels relabelled,
    and an environment read through any frame reads the file at frame^T of each direction."""
    from envbake.sphere.frames import frame_matrix
    for lattice in ("gl", "exr"):
        faces = direction_coded(g.cube_directions(16, lattice))
        for f in (frame_matrix(90, "z", "x"), frame_matrix(180, "y", "z")):
            got = to_cube(Source("cube", faces, lattice, f), 16, lattice)
            np.testing.assert_allclose(got, direction_coded(g.cube_directions(16, lattice) @ f), atol=1e-6)
    ll = direction_coded(g.latlong_directions(256, 128))
    for f in (frame_matrix(90, "z", "x"), frame_matrix(-37, "z", "z")):
        got = to_cube(Source("latlong", ll, "gl", f), 16)
        assert np.abs(got - direction_coded(g.cube_directions(16) @ f)).max() < 0.01


def test_cube_to_latlong_by_overlaps_and_sub_samples():
    """to_latlong of a cube finer than the latlong (the overlaps, scattered) and of a coarser
    one (bilinear sub-samples): a constant stays constant, a direction-coded cube reads its
    directions, energy is kept."""
    faces = direction_coded(g.cube_directions(64))
    for width in (128, 512):
        ll = to_latlong(Source("cube", faces), width)
        assert np.abs(ll - direction_coded(g.latlong_directions(width, width // 2))).max() < 0.01
        np.testing.assert_allclose(_energy_latlong(ll), _energy_cube(faces), rtol=2e-3)


def test_level0_is_the_same_for_any_thread_count():
    """The weights are applied on numba's threads, each texel by one of them: the same bits
    with one thread or all."""
    import numba
    img = np.random.default_rng(5).uniform(0.1, 2.0, (64, 128, 3)).astype(np.float32)
    runs = []
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        runs.append(to_cube(Source("latlong", img), 16))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.array_equal(*runs)


def test_a_coarse_cube_is_read_bilinearly_across_its_edges():
    """A cube with fewer texels than the output is read as its bilinear interpolant, across
    face edges (padded faces): a direction-coded 16 cube on a 32 cube reads its directions,
    no seam; a constant stays constant."""
    faces = direction_coded(g.cube_directions(16))
    up = to_cube(Source("cube", faces), 32)
    assert np.abs(up - direction_coded(g.cube_directions(32))).max() < 0.01
    np.testing.assert_allclose(to_cube(Source("cube", np.full((6, 8, 8, 3), 1.5, np.float32)), 32),
                               1.5, rtol=1e-6)
