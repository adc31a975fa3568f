"""envbake convert and info, driven through the command line."""
import json

import numpy as np
import pytest

from envbake.sphere import geometry as g
from envbake.pipeline.inputs import load_environment
from envbake.io.images import read_image
from envbake.io.layouts import faces_from_layout

from conftest import direction_coded

LAYOUT_EXT = [("cube", "dds"), ("cube", "exr"), ("hcross", "exr"), ("vcross", "exr"),
              ("hstrip", "exr"), ("vstrip", "hdr"), ("latlong", "exr"), ("latlong", "hdr"),
              ("hcross", "dds")]


@pytest.mark.parametrize("layout,ext", LAYOUT_EXT)
def test_direction_coded_lands_on_the_right_faces(run, tmp_path, direction_latlong, layout, ext):
    out = tmp_path / f"out.{ext}"
    size = 64 if layout == "latlong" else 16
    r = run("convert", direction_latlong, "-o", out, "--layout", layout, "--size", size,
            "--pixel-format", "rgba32f")
    assert r.exit_code == 0, r.stderr
    env = load_environment(out)
    if layout == "latlong":
        assert env.kind == "latlong" and env.pixels.shape == (32, 64, 3)
        want = direction_coded(g.latlong_directions(64, 32))
    else:
        assert env.kind == "cube" and env.pixels.shape == (6, 16, 16, 3)
        assert env.lattice == ("exr" if (layout, ext) == ("cube", "exr") else "gl")
        want = direction_coded(g.cube_directions(16, env.lattice))
    tol = 0.01 if ext == "hdr" else 0.02     # RGBE keeps 8 mantissa bits
    assert np.abs(env.pixels - want).max() < tol + 0.02
    # and back to latlong
    back = tmp_path / "back.exr"
    assert run("convert", out, "-o", back, "--layout", "latlong", "--size", 64).exit_code == 0
    np.testing.assert_allclose(load_environment(back).pixels,
                               direction_coded(g.latlong_directions(64, 32)), atol=0.05)


def test_cross_layouts_are_the_spec_ones(run, tmp_path, direction_latlong):
    out = tmp_path / "cross.exr"
    assert run("convert", direction_latlong, "-o", out, "--layout", "hcross", "--size", 8).exit_code == 0
    img = read_image(out).pixels
    assert img.shape[:2] == (24, 32)
    centre = lambda cell: img[cell[1] * 8 + 4, cell[0] * 8 + 4, :3]   # noqa: E731
    # row 1: -X +Z +X -Z; +Y above +Z; -Y below +Z (colour = 0.5 + 0.5 direction)
    for cell, d in [((0, 1), (-1, 0, 0)), ((1, 1), (0, 0, 1)), ((2, 1), (1, 0, 0)),
                    ((3, 1), (0, 0, -1)), ((1, 0), (0, 1, 0)), ((1, 2), (0, -1, 0))]:
        np.testing.assert_allclose(centre(cell), 0.5 + 0.5 * np.array(d), atol=0.1)
    out = tmp_path / "vcross.exr"
    assert run("convert", direction_latlong, "-o", out, "--layout", "vcross", "--size", 8).exit_code == 0
    img = read_image(out).pixels
    assert img.shape[:2] == (32, 24)
    np.testing.assert_allclose(img[3 * 8 + 4, 8 + 4, :3], [0.5, 0.5, 0.0], atol=0.1)   # -Z below -Y
    # -Z is rotated 180 degrees: its top row borders -Y, so it looks further down (smaller G)
    assert img[3 * 8, 8 + 4, 1] < img[4 * 8 - 1, 8 + 4, 1]


def test_hcross_input_detected_and_exact(run, tmp_path):
    from envbake.io.images import write_image
    from envbake.io.layouts import layout_from_faces
    faces = direction_coded(g.cube_directions(16))
    path = tmp_path / "in_cross.exr"
    write_image(path, layout_from_faces(faces, "hcross"), "float")
    env = load_environment(path)
    assert env.layout == "hcross"
    np.testing.assert_array_equal(env.pixels, faces)
    np.testing.assert_array_equal(faces_from_layout(layout_from_faces(faces, "vcross"), "vcross"), faces)


def test_six_face_files(tmp_path):
    from envbake.io.images import write_image
    faces = direction_coded(g.cube_directions(8))
    for f, short in enumerate(g.FACE_SHORT):
        write_image(tmp_path / f"sky_{short}.exr", faces[f], "float")
    env = load_environment(str(tmp_path / "sky_{face}.exr"))
    assert env.kind == "cube"
    np.testing.assert_array_equal(env.pixels, faces)


def test_exr_cube_chain_is_whole_and_declared(run, tmp_path, direction_latlong):
    out = tmp_path / "c.exr"
    assert run("convert", direction_latlong, "-o", out, "--layout", "cube", "--size", 16).exit_code == 0
    img = read_image(out, all_levels=True)
    assert img.cube_env and img.attributes["envbake:levels"] == 1
    assert [lv.shape[:2] for lv in img.mips[0]] == [(96, 16), (48, 8), (24, 4), (12, 2), (6, 1), (3, 1), (1, 1)]


def test_info_json(run, tmp_path, direction_latlong):
    out = tmp_path / "c.dds"
    assert run("convert", direction_latlong, "-o", out, "--size", 8).exit_code == 0
    r = run("info", direction_latlong, out, "--json")
    assert r.exit_code == 0
    a, b = json.loads(r.stdout)
    assert a["layout"] == "latlong" and a["width"] == 256 and a["nan"] == 0
    assert a["channels"][0]["max"] <= 1.0 and a["channels"][1]["min"] >= 0.0
    assert b["container"] == "dds" and b["layout"] == "cube" and b["format"] == "rgba16f"
    assert b["levels"] == 1 and b["width"] == 8
    r = run("info", direction_latlong)
    assert "layout latlong" in r.stdout and "NaN 0, Inf 0, negative 0" in r.stdout


def test_colour_space_conversion_uses_colour_science(tmp_path, latlong_file):
    from envbake.lighting.colour import _colour
    colour = _colour()
    px = np.zeros((16, 32, 3), np.float32)
    px[...] = [0.2, 0.5, 0.8]
    path = latlong_file(px)
    env = load_environment(path, input_space="ACEScg")
    m = colour.matrix_RGB_to_RGB(colour.RGB_COLOURSPACES["ACEScg"], colour.RGB_COLOURSPACES["sRGB"],
                                 chromatic_adaptation_transform="Bradford")
    want = np.maximum(m @ np.array([0.2, 0.5, 0.8]), 0)
    np.testing.assert_allclose(env.pixels[0, 0], want, rtol=1e-5)
    from envbake.lighting.colour import luminance_weights
    np.testing.assert_allclose(luminance_weights("ACEScg"),
                               colour.RGB_COLOURSPACES["ACEScg"].matrix_RGB_to_XYZ[1])
