"""--rotate, --up and --mirror: the world frame of engines that differ from envbake's, applied
exactly at every lookup and to every integrated texel. A direction-coded map (colour = the
file's direction) through each option lands where the option says."""
import numpy as np
import pytest

import envbake
from envbake.io.dds import read_dds
from envbake.sphere import geometry as g
from envbake.sphere.frames import frame_matrix

from conftest import DATA, direction_coded

OPTIONS = [
    ((), frame_matrix()),
    (("--rotate", "90"), frame_matrix(90)),
    (("--rotate", "-30"), frame_matrix(-30)),
    (("--up", "z"), frame_matrix(up="z")),
    (("--mirror", "x"), frame_matrix(mirror="x")),
    (("--mirror", "z"), frame_matrix(mirror="z")),
    (("--rotate", "90", "--mirror", "x", "--up", "z"), frame_matrix(90, "z", "x")),
]


def test_the_matrices_say_what_the_options_say():
    F = frame_matrix(90)
    np.testing.assert_allclose(F @ [1, 0, 0], [0, 0, -1], atol=1e-15)   # right-handed about +Y
    np.testing.assert_allclose(F @ [0, 1, 0], [0, 1, 0])
    U = frame_matrix(up="z")
    np.testing.assert_array_equal(U @ [0, 1, 0], [0, 0, 1])               # the sky's up is +Z
    np.testing.assert_array_equal(U @ [0, 0, -1], [0, 1, 0])              # the latlong centre
    assert np.linalg.det(frame_matrix(mirror="x")) == -1 and np.linalg.det(U) == 1
    for _, F in OPTIONS:
        np.testing.assert_allclose(F @ F.T, np.eye(3), atol=1e-15)
    # Unreal's axes (left-handed: X forward, Y right, Z up) from envbake's (-Z forward, +X right)
    unreal = frame_matrix(90, "z", "x")
    np.testing.assert_allclose(unreal @ [0, 0, -1], [1, 0, 0], atol=1e-15)   # forward -> +X
    np.testing.assert_allclose(unreal @ [1, 0, 0], [0, 1, 0], atol=1e-15)    # right -> +Y
    np.testing.assert_allclose(unreal @ [0, 1, 0], [0, 0, 1], atol=1e-15)    # up -> +Z


@pytest.mark.parametrize("args,F", OPTIONS)
def test_a_direction_coded_map_lands_where_the_option_says(run, tmp_path, direction_latlong, args, F):
    # world texel w shows the file's colour at F^T w
    out = tmp_path / "cube.dds"
    assert run("convert", direction_latlong, "-o", out, "--layout", "cube", "--size", 16,
               "--pixel-format", "rgba32f", *args).exit_code == 0
    w = g.cube_directions(16)
    np.testing.assert_allclose(read_dds(out).levels[0][..., :3], direction_coded(w @ F), atol=0.03)
    # EXR cubes (OpenEXR's lattice), the specular level 0 and the irradiance follow the same frame
    exr = tmp_path / "cube.exr"
    assert run("convert", direction_latlong, "-o", exr, "--layout", "cube", "--size", 16, *args).exit_code == 0
    np.testing.assert_allclose(envbake.load_environment(exr).pixels,
                               direction_coded(g.cube_directions(16, "exr") @ F), atol=0.03)
    spec = tmp_path / "spec.dds"
    assert run("prefilter", direction_latlong, "-o", spec, "--size", 16, "--levels", 2,
               "--pixel-format", "rgba32f", *args).exit_code == 0
    np.testing.assert_allclose(read_dds(spec).levels[0][..., :3], direction_coded(w @ F), atol=0.03)
    irr = tmp_path / "irr.dds"
    assert run("irradiance", direction_latlong, "-o", irr, "--size", 8, "--pixel-format", "rgba32f",
               "--window", "none", *args).exit_code == 0
    n = g.cube_directions(8)
    np.testing.assert_allclose(read_dds(irr).levels[0][..., :3], 0.5 + (n @ F) / 3, atol=3e-3)


def test_frames_through_the_api_and_on_cube_inputs(tmp_path):
    F = frame_matrix(90, "z", "x")
    cube_in = envbake.load_environment(f"{DATA}/direction_hcross.exr", rotate=90, up="z", mirror="x")
    np.testing.assert_array_equal(cube_in.frame, F)
    # exact irradiance and SH of a cube input through the frame: E/pi = 0.5 + (F^T n)/3
    n = g.cube_directions(8)
    exact = envbake.irradiance(cube_in, size=8, method="exact")
    np.testing.assert_allclose(exact, 0.5 + (n @ F) / 3, atol=5e-3)
    sh = envbake.irradiance(cube_in, size=8, window="none")
    np.testing.assert_allclose(sh, 0.5 + (n @ F) / 3, atol=3e-3)
    m = envbake.bake(f"{DATA}/direction.exr", tmp_path / "b", size=16, lut_size=8, lut_samples=16,
                     up="z")
    assert m["conventions"]["frame"]["up"] == "z"
    assert m["conventions"]["frame"]["matrix"] == frame_matrix(up="z").tolist()


def test_a_sun_through_a_frame_keeps_its_energy_and_moves(tmp_path):
    """The hot-texel path (a sun as exact points) follows the frame too."""
    from envbake.sphere.environment import Environment
    d = g.latlong_directions(256, 128)
    img = np.full(d.shape, 0.2, np.float32)
    sun = np.array([0.0, 0.6, -0.8])
    img[d @ sun > np.cos(np.radians(2.5))] = 5e4
    F = frame_matrix(90, "z")
    plain = envbake.prefilter(Environment("latlong", img), size=16, levels=3)
    turned = envbake.prefilter(Environment("latlong", img, frame=F), size=16, levels=3)
    for a, b in zip(plain, turned):
        ea = (a * g.cube_solid_angles(a.shape[1])[None, :, :, None]).sum()
        eb = (b * g.cube_solid_angles(b.shape[1])[None, :, :, None]).sum()
        assert eb == pytest.approx(ea, rel=2e-3)
    # the brightest texel of level 0 looks along F @ sun
    lum = turned[0][..., 1]
    face, j, i = np.unravel_index(lum.argmax(), lum.shape)
    assert g.cube_directions(16)[face, j, i] @ (F @ sun) > 0.99
