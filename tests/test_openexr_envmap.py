"""OpenEXR cube env maps as OpenEXR defines them, checked with OpenEXR's own exrenvmap:
envbake's EXR cubes turned into latlongs by `exrenvmap -l`, and exrenvmap's cubes read by
envbake, agree with the source within what resampling explains, on a photographed HDRI."""
import subprocess

import numpy as np
import pytest

import envbake
from envbake.io.images import read_image, write_image
from envbake.lighting.colour import luminance_weights
from envbake.sphere.environment import Environment
from envbake.sphere.resample import sample_latlong

from clients import executable, real_hdri

W = luminance_weights()


def openexr_latlong_directions(width, height):
    """ImfEnvmap's LatLongMap::direction of every pixel, written out from OpenEXR's source:
    latitude = -pi (y/(H-1) - 1/2), longitude = -2 pi (x/(W-1) - 1/2),
    direction = (sin(lon) cos(lat), sin(lat), cos(lon) cos(lat))."""
    lat = -np.pi * (np.arange(height) / (height - 1) - 0.5)
    lon = -2 * np.pi * (np.arange(width) / (width - 1) - 0.5)
    lat, lon = np.meshgrid(lat, lon, indexing="ij")
    return np.stack([np.sin(lon) * np.cos(lat), np.sin(lat), np.cos(lon) * np.cos(lat)], -1)


def _read_at(latlong, dirs):
    flat = dirs.reshape(-1, 3)
    return np.array([sample_latlong(latlong, *d) for d in flat]).reshape(dirs.shape)


def _median_error(a, b):
    la, lb = a @ W, b @ W
    return float(np.median(np.abs(la - lb) / np.maximum(lb, 1e-6)))


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    return envbake.load_environment(real_hdri(tmp_path_factory, "city"))


def test_exrenvmap_reads_envbake_cubes(tmp_path, source, run):
    exe = executable("exrenvmap", "openexr")
    cube = tmp_path / "cube.exr"
    assert run("convert", source.source, "-o", cube, "--layout", "cube", "--size", 128,
               "--pixel-format", "rgba32f").exit_code == 0
    latlong = tmp_path / "ll.exr"
    r = subprocess.run([exe, "-l", "-w", "512", str(cube), str(latlong)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    theirs = read_image(latlong).pixels[..., :3]
    want = _read_at(source.pixels, openexr_latlong_directions(512, 256))
    assert _median_error(theirs, want) < 0.03
    # and envbake reads exrenvmap's latlong (envmap = latlong, centre down +Z) as OpenEXR means it
    assert _median_error(envbake.load_environment(latlong).pixels, source.pixels) < 0.03


def test_envbake_reads_exrenvmap_cubes(tmp_path, source):
    exe = executable("exrenvmap", "openexr")
    openexr_latlong = tmp_path / "in.exr"
    write_image(openexr_latlong, _read_at(source.pixels, openexr_latlong_directions(512, 256)), "float")
    cube = tmp_path / "cube.exr"
    r = subprocess.run([exe, "-li", "-c", "-w", "128", str(openexr_latlong), str(cube)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    env = envbake.load_environment(cube)
    assert env.kind == "cube" and env.lattice == "exr" and env.layout == "exr-cube"
    assert _median_error(env.latlong(512), source.pixels) < 0.03
    # the same faces taken for the OpenGL table are far off: the comparison has teeth
    assert _median_error(Environment("cube", env.pixels).latlong(512), source.pixels) > 0.06
    # SH of exrenvmap's cube (its own lattice and solid angles) match the source's
    a, b = envbake.sh(env, window="none").radiance, envbake.sh(source, window="none").radiance
    assert np.abs(a - b).max() < 0.02 * np.abs(b[0]).max()


def test_bad_openexr_envmaps_are_named(tmp_path, run):
    from envbake.pipeline.outputs import write_cube
    cube = tmp_path / "c.exr"
    write_cube(cube, [[np.ones((6, 4, 4, 3), np.float32)]], "rgba16f", lattice="exr")
    data = bytearray(cube.read_bytes())
    at = data.find(b"envmap\0envmap\0") + 18
    data[at] = 7
    bad = tmp_path / "bad.exr"
    bad.write_bytes(bytes(data))
    for args in (("info", bad), ("convert", bad, "-o", tmp_path / "o.dds")):
        r = run(*args)
        assert r.exit_code == 2 and "envmap attribute has an unknown value 7" in r.stderr
    strip = tmp_path / "strip.exr"          # envmap = cube, but not six square faces
    write_image(strip, np.ones((20, 4, 3), np.float32), "half", {"textureformat": "CubeFace Environment"})
    r = run("convert", strip, "-o", tmp_path / "o.dds")
    assert r.exit_code == 2 and "4x20" in r.stderr and "1x6" in r.stderr
