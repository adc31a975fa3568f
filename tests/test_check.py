"""`envbake check`: envbake's own bakes pass; altered copies fail and their conventions are
named; a bake of another source fails with large errors; every file kind and pattern reads."""
import json
import math
import os
import shutil
import sys

import numpy as np
import pytest

import envbake
from conftest import DATA
from envbake.io.images import write_image
from envbake.lighting.lut import brdf_lut
from envbake.lighting.roughness import MAPPINGS, level_roughness
from envbake.lighting.specular import prefilter_environment
from envbake.pipeline.inputs import load_environment, read_cube_levels
from envbake.pipeline.outputs import write_cube, write_lut
from envbake.sphere.geometry import FACE_SHORT

sys.path.insert(0, DATA)
SIZE = 64          # levels 64, 32, 16, 8
BAKE = dict(size=SIZE, irradiance_size=16, lut_size=32)


@pytest.fixture(scope="module")
def city(tmp_path_factory):
    """An environment without symmetries (random skyline) and its envbake bake."""
    from generate import city_latlong
    root = tmp_path_factory.mktemp("check")
    source = str(root / "city.exr")
    write_image(source, city_latlong(256), "float")
    envbake.bake(source, str(root / "bake"), **BAKE)
    return root, source


def _findings(result, what):
    return [f for f in result.findings if f.what == what]


def _write_specular(path, levels):
    write_cube(str(path), [levels], "rgba32f")


def test_own_bake_passes(city, run):
    root, source = city
    result = envbake.check(str(root / "bake"), source)
    assert result.passed and not result.findings
    kinds = [(f.file, f.level) for f in result.figures]
    assert ("specular.dds", 3) in kinds and ("irradiance.dds", None) in kinds
    assert {f.kind for f in result.figures} == {"specular", "irradiance", "sh", "lut"}
    assert max(f.mean for f in result.figures) < 3.0
    r = run("check", root / "bake", "-s", source)
    assert r.exit_code == 0, r.output
    assert "specular.dds" in r.output and "r = 0.333" in r.output and "pass:" in r.output
    doc = json.loads(run("check", root / "bake", "-s", source, "--json").output)
    assert doc["passed"] is True and len(doc["figures"]) == len(result.figures)


def test_detect_names_envbakes_own_conventions(city):
    root, source = city
    result = envbake.check(str(root / "bake"), source, detect=True)
    assert result.passed
    found = {(f.file, f.what): f for f in result.findings}
    assert found["specular.dds", "orientation"].envbake
    assert found["specular.dds", "orientation"].options == ""
    assert found["specular.dds", "roughness"].envbake
    assert found["brdf_lut.dds", "lut"].envbake
    assert found["irradiance.dds", "irradiance"].envbake
    assert found["sh.json", "sh basis"].envbake


def test_each_file_on_its_own(city, tmp_path):
    """Single files: kinds guessed from the file, the EXR lattice and a cmgen-style
    m{level}_{face}.exr pattern read level by level."""
    root, source = city
    for name, kind in (("specular.dds", "specular"), ("irradiance.dds", "irradiance"),
                       ("sh.json", "sh"), ("brdf_lut.dds", "lut")):
        result = envbake.check(str(root / "bake" / name), source)
        assert result.passed and {f.kind for f in result.figures} == {kind}, name
    exr = tmp_path / "exr"
    envbake.bake(source, str(exr), container="exr", **BAKE)
    assert envbake.check(str(exr / "specular.exr"), source).passed
    levels, _ = read_cube_levels(str(root / "bake" / "specular.dds"))
    for level, faces in enumerate(levels):
        for face, short in enumerate(FACE_SHORT):
            write_image(str(tmp_path / f"m{level}_{short}.exr"), faces[face], "float")
    result = envbake.check(str(tmp_path / "m{level}_{face}.exr"), source)
    assert result.passed and [f.level for f in result.figures] == [0, 1, 2, 3]


def test_a_flipped_face_is_found(city, tmp_path, run):
    root, source = city
    levels, _ = read_cube_levels(str(root / "bake" / "specular.dds"))
    altered = [lv.copy() for lv in levels]
    for lv in altered:
        lv[0] = lv[0][::-1]                                 # +X upside down (the skyline)
    _write_specular(tmp_path / "flip.dds", altered)
    result = envbake.check(str(tmp_path / "flip.dds"), source)
    assert not result.passed and not result.figures[0].passed
    faces = _findings(result, "face")
    assert [f.description.split(" (")[0] for f in faces] == ["face +X flipped upside down"]
    r = run("check", tmp_path / "flip.dds", "-s", source)
    assert r.exit_code == 1 and "FAIL" in r.output and "face +X flipped upside down" in r.output


@pytest.mark.parametrize("frame, options", [({"rotate": 90}, "--rotate 90"),
                                            ({"mirror": "x"}, "--mirror x"),
                                            ({"up": "z"}, "--up z")])
def test_a_rotated_or_mirrored_cube_is_named_as_options(city, tmp_path, frame, options):
    root, source = city
    env = load_environment(source, **frame)
    _write_specular(tmp_path / "turned.dds", prefilter_environment(env, SIZE))
    result = envbake.check(str(tmp_path / "turned.dds"), source)
    assert not result.passed
    (orientation,) = _findings(result, "orientation")
    assert orientation.options == options and not orientation.envbake
    assert orientation.error < 1.0
    # read with the same options, the same file passes
    assert envbake.check(str(tmp_path / "turned.dds"), source, **frame).passed


def test_irradiance_times_pi_is_found(city, tmp_path):
    root, source = city
    levels, _ = read_cube_levels(str(root / "bake" / "irradiance.dds"))
    write_cube(str(tmp_path / "irr.dds"), [[levels[0] * math.pi]], "rgba32f")
    result = envbake.check(str(tmp_path / "irr.dds"), source, kind="irradiance")
    assert not result.passed
    (scale,) = _findings(result, "scale")
    assert "stores E, pi times E/pi" in scale.description


@pytest.mark.parametrize("mapping", ["filament", "linear-alpha", "cmft"])
def test_levels_relabelled_with_another_roughness_mapping(city, tmp_path, mapping):
    root, source = city
    env = load_environment(source)
    roughness = [level_roughness(mapping, i, 4) for i in range(4)]
    _write_specular(tmp_path / "m.dds", prefilter_environment(env, SIZE, roughness=roughness))
    result = envbake.check(str(tmp_path / "m.dds"), source)
    assert not result.passed
    (found,) = _findings(result, "roughness")
    assert found.description.startswith("roughness per level: " + MAPPINGS[mapping])
    assert found.error < 3.0


def test_transposed_and_multiscatter_luts_are_found(tmp_path):
    source = os.path.join(DATA, "sky_sun.hdr")
    lut = brdf_lut(32)
    write_lut(str(tmp_path / "t.dds"), np.ascontiguousarray(lut.swapaxes(0, 1)), "rg32f")
    result = envbake.check(str(tmp_path / "t.dds"), source, kind="lut")
    assert not result.passed
    (found,) = result.findings
    assert "axes swapped (NoV down the rows" in found.description and found.options is None
    write_lut(str(tmp_path / "m.dds"), brdf_lut(32, multiscatter=True), "rg32f", multiscatter=True)
    (found,) = envbake.check(str(tmp_path / "m.dds"), source, kind="lut").findings
    assert found.description.startswith("multiscatter") and found.options == "--multiscatter"


def test_a_bake_of_another_source_fails_with_large_errors(city, run):
    root, _ = city
    result = envbake.check(str(root / "bake"), os.path.join(DATA, "sky_sun.hdr"))
    assert not result.passed
    cube_rows = [f for f in result.figures if f.kind in ("specular", "irradiance")]
    assert all(f.mean > 20.0 for f in cube_rows)
    r = run("check", root / "bake", "-s", os.path.join(DATA, "sky_sun.hdr"))
    assert r.exit_code == 1


def test_bad_input_is_exit_2(city, tmp_path, run):
    root, source = city
    os.makedirs(tmp_path / "empty")
    for args in ([tmp_path / "missing.dds", "-s", source], [tmp_path / "empty", "-s", source],
                 [root / "bake", "-s", tmp_path / "missing.exr"]):
        r = run("check", *args)
        assert r.exit_code == 2, r.output
        assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_figures_do_not_depend_on_the_checkout(city, tmp_path):
    """The texel sample is fixed: the same figures from a copy elsewhere."""
    root, source = city
    shutil.copytree(root / "bake", tmp_path / "copy")
    a = envbake.check(str(root / "bake"), source).figures
    b = envbake.check(str(tmp_path / "copy"), source).figures
    assert [(f.mean, f.p99) for f in a] == [(f.mean, f.p99) for f in b]
