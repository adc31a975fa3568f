"""A cube map in is level 0 out (#35): a cube on the output's lattice is its own level 0
(bit-exact in rgba32f), a cube 2^k times larger gives exact 2^k x 2^k means, through every
container and layout that holds a cube; `check` holds level 0 to that, so a blurred level 0
fails."""
import sys

import numpy as np
import pytest

import naive
from clients import real_hdri
from conftest import DATA, invoke
from envbake.pipeline.inputs import read_cube_levels, read_raw
from envbake.pipeline.outputs import write_cube

sys.path.insert(0, DATA)
from generate import city_latlong  # noqa: E402

FACE = 32


@pytest.fixture(scope="module")
def latlong(tmp_path_factory):
    """A 256 x 128 city (detail at every scale, windows) with a hot texel."""
    from envbake.io.images import write_image
    img = city_latlong(256)
    img[40, 77] = 5000.0
    path = tmp_path_factory.mktemp("cube_inputs") / "city.exr"
    write_image(path, img, "float")
    return path


def _level0(path, out, size, *options):
    r = invoke("prefilter", path, "-o", out, "--size", size, "--levels", 1, *options)
    assert r.exit_code == 0, r.stderr
    return read_cube_levels(out)[0][0]


CONTAINERS = [("cube", "dds"), ("cube", "ktx2"), ("hcross", "exr"), ("vcross", "exr"),
              ("hstrip", "exr"), ("vstrip", "exr"), ("cube", "exr")]


@pytest.mark.parametrize("layout,ext", CONTAINERS)
def test_a_cube_on_the_output_lattice_is_level0(latlong, tmp_path, layout, ext):
    """convert to each container or layout, prefilter: level 0 is the file's cube, bit for
    bit (rgba32f; an OpenEXR cube on OpenEXR's lattice, prefiltered into an OpenEXR cube)."""
    cube = tmp_path / f"cube.{ext}"
    r = invoke("convert", latlong, "-o", cube, "--layout", layout, "--size", FACE,
               "--pixel-format", "rgba32f")
    assert r.exit_code == 0, r.stderr
    out = tmp_path / ("level0.exr" if (layout, ext) == ("cube", "exr") else "level0.dds")
    level0 = _level0(cube, out, FACE, "--pixel-format", "rgba32f")
    kind, faces, _, lattice, _ = read_raw(cube)
    assert kind == "cube" and faces.shape == (6, FACE, FACE, 3)
    assert np.array_equal(level0, faces), np.abs(level0 - faces).max()


@pytest.mark.parametrize("target,name", [("filament", "city_skybox.ktx"), ("babylon", "city.env")])
def test_engine_cubes_are_level0(latlong, tmp_path, target, name):
    """Filament's KTX1 skybox and Babylon's .env as inputs: level 0 is their cube."""
    r = invoke("bake", latlong, "-o", tmp_path / "bake", "--target", target, "--size", FACE)
    assert r.exit_code == 0, r.stderr
    source = tmp_path / "bake" / name
    level0 = _level0(source, tmp_path / "level0.dds", FACE, "--pixel-format", "rgba32f")
    assert np.array_equal(level0, read_raw(source)[1])


@pytest.mark.parametrize("layout,ext", [("cube", "dds"), ("vcross", "exr")])
def test_a_cube_twice_as_large_gives_its_2x2_means(latlong, tmp_path, layout, ext):
    """A 64 cube prefiltered at 32: each level-0 texel the solid-angle-weighted mean of its
    2 x 2 (tests/naive.py's, with its own solid angles)."""
    cube = tmp_path / f"cube.{ext}"
    assert invoke("convert", latlong, "-o", cube, "--layout", layout, "--size", 2 * FACE,
                  "--pixel-format", "rgba32f").exit_code == 0
    level0 = _level0(cube, tmp_path / "level0.dds", FACE, "--pixel-format", "rgba32f")
    want = naive.cube_box_means(read_raw(cube)[1].astype(np.float64), FACE)
    np.testing.assert_allclose(level0, want, rtol=2e-6, atol=1e-7)
    assert level0.max() == pytest.approx(want.max(), rel=1e-6)     # the hot texel, a quarter


def test_a_photographed_cube_bakes_to_itself_with_its_hot_texel(tmp_path_factory, tmp_path):
    """The issue's case: a photographed interior converted to a 256 vertical cross, and the
    same faces as a DDS cube with one texel 1000 times brighter, baked at the default 256:
    level 0 is each input (half floats as stored), the hot texel where it was, at its value."""
    hdri = real_hdri(tmp_path_factory, "hall")
    cross = tmp_path / "hall_vcross.exr"
    assert invoke("convert", hdri, "-o", cross, "--layout", "vcross", "--size", 256).exit_code == 0
    faces = read_raw(cross)[1]
    assert invoke("bake", cross, "-o", tmp_path / "bake").exit_code == 0
    assert np.array_equal(read_cube_levels(tmp_path / "bake" / "specular.dds")[0][0], faces)
    hot = faces.copy()
    hot[2, 100, 37] = 1000.0 * hot.mean()
    dds = tmp_path / "hot.dds"
    write_cube(str(dds), [[hot]], "rgba32f")
    assert invoke("bake", dds, "-o", tmp_path / "hot", "--pixel-format", "rgba32f").exit_code == 0
    assert np.array_equal(read_cube_levels(tmp_path / "hot" / "specular.dds")[0][0], hot)


def _blurred(faces):
    """Each face blurred by (1, 6, 1)/8 along each axis, edges clamped."""
    out = faces.astype(np.float64)
    for axis in (1, 2):
        pad = np.concatenate([out.take([0], axis), out, out.take([-1], axis)], axis)
        n = faces.shape[axis]
        out = (pad.take(range(0, n), axis) + 6 * pad.take(range(1, n + 1), axis)
               + pad.take(range(2, n + 2), axis)) / 8
    return out.astype(np.float32)


def test_check_fails_a_blurred_level0_of_a_cube_input(latlong, tmp_path):
    """check with the cube as the source: its own faces as level 0 pass (0 error); the faces
    blurred by (1, 6, 1)/8, what envbake 0.1 made of a cube input, fail."""
    import envbake
    cube = tmp_path / "cube.dds"
    assert invoke("convert", latlong, "-o", cube, "--layout", "cube", "--size", 64,
                  "--pixel-format", "rgba32f").exit_code == 0
    faces = read_raw(cube)[1]
    rows = {}
    for label, level0 in (("itself", faces), ("blurred", _blurred(faces))):
        path = tmp_path / f"{label}.dds"
        write_cube(str(path), [[level0]], "rgba32f")
        result = envbake.check(str(path), str(cube), kind="specular")
        (row,) = [f for f in result.figures if f.level == 0]
        rows[label] = row
    assert rows["itself"].passed and rows["itself"].mean < 1e-4, rows["itself"]
    assert not rows["blurred"].passed and rows["blurred"].mean > 4 * rows["blurred"].tolerance, \
        rows["blurred"]
