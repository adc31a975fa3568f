"""The specular core on photographed HDRIs: level 0 is the source's own area average (no grid
from splatted points), and `envbake check` measures it against a reference that shares none
of the baker's split, points or samples, so a splatted level 0 fails."""
import math
import os

import numpy as np
import pytest

import envbake
import naive
from clients import HDRIS, real_hdri
from envbake.audit import reference
from envbake.lighting.colour import luminance_weights
from envbake.sphere import geometry as g
from envbake.sphere.environment import Environment

SIZE = 256
TEXELS = 1500
FAILURES = os.environ.get("ENVBAKE_FAILURES", os.path.join(os.path.dirname(__file__), "failures"))


@pytest.mark.parametrize("name", HDRIS)
def test_level0_is_the_area_average_of_the_source(tmp_path_factory, name):
    """Level 0 against tests/naive.py's area average (the 512 x 256 photograph is coarser
    than a 256 cube: its bilinear interpolant, 8 x 8 sub-samples a texel) at 1500 texels:
    mean within 0.1%, and no texel off by 2% where the source is smooth (its sub-samples
    within 10% of each other)."""
    env = envbake.load_environment(real_hdri(tmp_path_factory, name))
    img = env.pixels.astype(np.float64)
    level0 = envbake.prefilter(env, size=SIZE, levels=1)[0]
    index = np.random.default_rng(7).choice(6 * SIZE * SIZE, TEXELS, replace=False)
    ref, lo, hi = naive.area_average(img, SIZE, index)
    w = luminance_weights(env.colour_space)
    y_ref = ref @ w
    floor = 0.01 * float(y_ref.mean())
    rel = np.abs(level0.reshape(-1, 3)[index].astype(np.float64) @ w - y_ref) / np.maximum(y_ref, floor)
    smooth = hi <= 1.1 * lo
    worst_smooth = float(rel[smooth].max()) if smooth.any() else 0.0
    if rel.mean() > 0.001 or worst_smooth > 0.02:
        os.makedirs(FAILURES, exist_ok=True)
        picture = naive.level0_error_picture(os.path.join(FAILURES, f"level0_{name}.png"), img, level0)
        pytest.fail(f"{name}: level 0 mean {rel.mean():.4%}, worst smooth texel "
                    f"{worst_smooth:.2%}; face -Z and its error in {picture}")


def splatted_level0(img, size, big, ratio=8.0, sub=4):
    """envbake 23be10a's level 0, by its rule: texels brighter than ratio x the mean luminance
    split off as sub x sub points, each splatted into the nearest texel of a big cube, the
    rest area-resampled, the sum reduced to `size` (a texel gets 1, 2 or 3 columns of points)."""
    from envbake.sphere.resample import Source, downsample_cube, to_cube
    h, w = img.shape[:2]
    lum = img @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    omega = np.broadcast_to(g.latlong_solid_angles(w, h)[:, None], (h, w))
    threshold = ratio * float((lum * omega).sum() / (4 * math.pi))
    scale = np.where(lum > threshold, threshold / np.maximum(lum, 1e-30), 1.0)
    residual = (img * scale[..., None]).astype(np.float32)
    rows, cols = np.nonzero(lum > threshold)
    off = (np.arange(sub) + 0.5) / sub
    phi = (2 * (cols[:, None, None] + off[None, None, :]) / w - 1) * math.pi
    theta = (rows[:, None, None] + off[None, :, None]) / h * math.pi
    d = np.stack(np.broadcast_arrays(np.sin(theta) * np.sin(phi), np.cos(theta),
                                     -np.sin(theta) * np.cos(phi)), -1).reshape(-1, 3)
    energy = (img - residual)[rows, cols].astype(np.float64) * omega[rows, cols][:, None] / sub ** 2
    cube = to_cube(Source("latlong", residual), big).astype(np.float64)
    face, fx, fy = g.directions_to_texel(d, big, "gl")
    col = np.clip(np.floor(fx + 0.5).astype(int), 0, big - 1)
    row = np.clip(np.floor(fy + 0.5).astype(int), 0, big - 1)
    np.add.at(cube, (face, row, col), np.repeat(energy, sub * sub, axis=0)
              / g.cube_solid_angles(big)[row, col][:, None])
    cube = cube.astype(np.float32)
    while cube.shape[1] > size:
        cube = downsample_cube(cube)
    return cube


def test_check_fails_a_splatted_level0_and_passes_ours(tmp_path_factory, tmp_path):
    """A level 0 made by 23be10a's splatting rule (the forest HDRI: a grid in the bright
    canopy) fails `check`; envbake's own passes, against the same reference."""
    from envbake.pipeline.outputs import write_cube
    path = real_hdri(tmp_path_factory, "forest")
    env = envbake.load_environment(path)
    splatted = splatted_level0(env.pixels, SIZE, 2 * SIZE)
    ours = envbake.prefilter(env, size=SIZE, levels=1)[0]
    rows = {}
    for label, faces in (("splatted", splatted), ("ours", ours)):
        write_cube(str(tmp_path / f"{label}.dds"), [[faces]])
        result = envbake.check(str(tmp_path / f"{label}.dds"), path, kind="specular")
        (row,) = [f for f in result.figures if f.level == 0]
        rows[label] = (row, result.passed)
    assert not rows["splatted"][1] and not rows["splatted"][0].passed, rows["splatted"]
    assert rows["splatted"][0].mean > 1.2 * rows["splatted"][0].tolerance, rows["splatted"][0]
    assert rows["ours"][1] and rows["ours"][0].mean < 0.05, rows["ours"][0]


def test_check_reference_is_the_direct_sum_of_the_definition():
    """check's specular reference (reference.py, lighting's lobe_sum kernel over the source's
    texels) against tests/naive.py's brute force, on a sky with a sun, narrow and wide lobes."""
    from test_prefilter import _sky_sun
    img = _sky_sun(128)
    env = Environment("latlong", img)
    texels = reference.SourceTexels(env)
    dirs = g.cube_directions(4).reshape(-1, 3)
    for alpha in (0.04, 0.16, 0.64, 1.0):
        got = reference.specular(texels, dirs, alpha)
        want = naive.prefilter_brute_force("latlong", img, dirs, alpha)
        np.testing.assert_allclose(got, want, rtol=1e-6)


def test_check_level0_reference_is_the_area_average():
    """check's level 0 (reference.level0: 24 x 24 sub-samples a texel) against tests/naive.py's
    area average, every texel, read both ways: a direction-coded map shrunk to a 32 x 32 cube
    (boxes: the map has more texels), and a 64 x 32 sky with a sun (30,000 x) on a 32 x 32
    cube (its bilinear interpolant), whose energy it keeps."""
    from conftest import direction_coded
    from test_prefilter import _sky_sun
    w = np.array([0.2126, 0.7152, 0.0722])
    for img, n, worst in ((direction_coded(g.latlong_directions(256, 128)).astype(np.float32), 32, 0.05),
                          (_sky_sun(64), 32, None)):
        index = np.arange(6 * n * n)
        got = reference.level0(Environment("latlong", img), n, "gl", index) @ w
        want = naive.area_average(img.astype(np.float64), n, index)[0] @ w
        rel = np.abs(got - want) / np.maximum(want, 1e-3 * want.mean())
        assert rel.mean() < 2e-3, rel.mean()
        assert worst is None or rel.max() < worst, rel.max()
        assert got.sum() == pytest.approx(want.sum(), rel=1e-3)
