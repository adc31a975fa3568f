import math

import numpy as np
import pytest

from envbake.sphere import geometry as g
from envbake.lighting.colour import luminance_weights
from envbake.sphere.environment import Environment
from envbake.lighting.specular import (default_levels, normalisation, prefilter_environment,
                              roughness_of_levels, sample_set)

import naive
from conftest import DATA, direction_coded


def _sky_sun(width=128, sun_ratio=30000.0, radius_deg=3.0):
    import sys
    sys.path.insert(0, DATA)
    from generate import sky
    d = g.latlong_directions(width, width // 2)
    img = sky(d)
    sun_dir = np.array([0.6, 0.5, -0.62])
    sun_dir /= np.linalg.norm(sun_dir)
    img[d @ sun_dir >= math.cos(math.radians(radius_deg))] = sun_ratio * img.mean()
    return img.astype(np.float32)


def test_levels_and_roughness_convention():
    assert default_levels(256) == 6 and default_levels(8) == 1 and default_levels(512) == 7
    assert roughness_of_levels(6) == pytest.approx([0, 0.2, 0.4, 0.6, 0.8, 1.0])


@pytest.mark.parametrize("alpha", [0.01, 0.16, 0.5, 1.0])
def test_normalisation_matches_numeric_integral(alpha):
    mu = (np.arange(400000) + 0.5) / 400000          # r.l over [0, 1]
    numeric = 2 * math.pi * np.mean(naive.ggx_d(np.sqrt((1 + mu) / 2), alpha) * mu)
    assert normalisation(alpha) == pytest.approx(numeric, rel=2e-3 if alpha < 0.05 else 1e-5)
    assert normalisation(1.0) == pytest.approx(1.0, rel=1e-6)    # D = 1/pi: the cosine lobe


def test_sample_set_is_the_ggx_lobe():
    dirs, nol, lod = sample_set(0.3, 4096, 64, 6.0)
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1) and (nol > 0).all()
    np.testing.assert_allclose(dirs[:, 2], nol)
    # the mean of n.l over the samples estimates C(alpha)/4 * 4 ... check via the ratio
    # E[(n.l) 1(n.l > 0)] = C(alpha) / 4 under pdf(l) = D/4
    assert nol.sum() / 4096 == pytest.approx(normalisation(0.3) / 4, rel=0.01)
    assert lod.min() >= 0 and lod.max() <= 6


def test_white_furnace_every_level_every_texel():
    env = Environment("latlong", np.full((64, 128, 3), 3.0, np.float32))
    for level in prefilter_environment(env, size=32, levels=6):
        np.testing.assert_allclose(level, 3.0, rtol=1e-5)


def test_level0_orientation_direction_coded():
    env = Environment("latlong", direction_coded(g.latlong_directions(256, 128)))
    chain = prefilter_environment(env, size=16, levels=3)
    assert [lv.shape for lv in chain] == [(6, 16, 16, 3), (6, 8, 8, 3), (6, 4, 4, 3)]
    assert np.abs(chain[0] - direction_coded(g.cube_directions(16))).max() < 0.03


def test_levels_against_brute_force_with_a_sun():
    img = _sky_sun(128)
    env = Environment("latlong", img)
    chain = prefilter_environment(env, size=32, levels=5)
    w = luminance_weights(env.colour_space)
    for level, r in zip(chain[1:], roughness_of_levels(5)[1:]):
        dirs = g.cube_directions(level.shape[1])
        ref = naive.prefilter_brute_force("latlong", img, dirs, r * r)
        rel = np.abs(level @ w - ref @ w) / (ref @ w)
        assert rel.mean() < 0.02, (r, rel.mean())
        assert rel.max() < 0.15, (r, rel.max())


def _dark_room(width=256):
    """A studio: a dark room (luminance ~0.01) lit by a few bright panels (up to 10^4x)."""
    d = g.latlong_directions(width, width // 2)
    img = np.full(d.shape, 0.01, np.float32) * (1.2 + 0.2 * d[..., 1:2])
    for centre, size, radiance in (([0.3, 0.8, -0.5], 0.25, 60.0), ([-0.7, 0.4, 0.6], 0.15, 120.0),
                                   ([0.9, 0.1, 0.4], 0.06, 3000.0)):
        c = np.array(centre) / np.linalg.norm(centre)
        img[d @ c > math.cos(size)] = radiance
    return img


def test_a_dark_room_with_bright_panels_against_brute_force():
    """Mostly dark scenes (mean 100s of times the median) keep the sampled levels within 3%:
    the hot threshold falls towards the mean there. Error as `envbake check` measures it."""
    from envbake.audit.measure import relative_errors
    img = _dark_room()
    env = Environment("latlong", img)
    chain = prefilter_environment(env, size=64, levels=4)
    w = luminance_weights(env.colour_space)
    for level, r in zip(chain[1:3], roughness_of_levels(4)[1:3]):
        dirs = g.cube_directions(level.shape[1]).reshape(-1, 3)[::5]
        ref = naive.prefilter_brute_force("latlong", img, dirs, r * r)
        got = level.reshape(-1, 3)[::5].astype(np.float64)
        assert relative_errors(got, ref, w).mean() < 0.03, (r, relative_errors(got, ref, w).mean())


def test_a_photographed_studio_against_brute_force(tmp_path_factory):
    """The studio HDRI (mean 150 x the median: softboxes in a dark room) at level r = 0.2:
    the residual's contrast bounded by 16 x the median keeps the dark walls from catching
    the sampled softboxes (bounded by 256 x the median: 2.4%)."""
    import envbake
    from clients import real_hdri
    from envbake.audit.measure import relative_errors
    env = envbake.load_environment(real_hdri(tmp_path_factory, "studio"))
    chain = prefilter_environment(env, size=64, levels=6)
    r = roughness_of_levels(6)[1]
    dirs = g.cube_directions(32).reshape(-1, 3)[::37]
    ref = naive.prefilter_brute_force(env.kind, env.pixels, dirs, r * r)
    got = chain[1].reshape(-1, 3)[::37].astype(np.float64)
    error = relative_errors(got, ref, luminance_weights(env.colour_space)).mean()
    assert error < 0.015, error


def test_the_hot_tree_matches_the_flat_sum():
    """Far hot clusters summed by coarse cells stay within 1% of summing every cluster."""
    from envbake.lighting.specular import Split, hot_sum
    rng = np.random.default_rng(3)
    dirs = rng.normal(size=(20000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    split = Split(None, dirs, rng.uniform(0, 1, (20000, 3)) * 1e-3, np.array([0.2126, 0.7152, 0.0722]))
    for alpha in (0.04, 0.36):
        tree, flat = split.hot_tree(alpha), split.hot_tree(alpha, near=math.inf)
        assert len(tree[0]) > len(flat[0]) and flat[5] == 0     # nodes above the clusters
        for r in g.cube_directions(4).reshape(-1, 3):
            a = np.array(hot_sum(*r, *tree[:6], np.empty(tree[6], np.int64), alpha))
            b = np.array(hot_sum(*r, *flat[:6], np.empty(flat[6], np.int64), alpha))
            assert np.abs(a - b).max() < 0.01 * b.mean(), (alpha, a, b)


def test_small_bright_disc_matches_analytic_convolution():
    background, radiance, radius = 0.5, 5000.0, math.radians(2.0)
    direction = np.array([0.0, 0.0, -1.0])            # the centre of the -Z face
    d = g.latlong_directions(1024, 512)
    img = np.full(d.shape, background, np.float32)
    inside = d @ direction >= math.cos(radius)
    img[inside] = radiance
    omega_map = np.repeat(g.latlong_solid_angles(1024, 512)[:, None], 1024, 1)
    held = omega_map[inside].sum() / (2 * math.pi * (1 - math.cos(radius)))   # latlong's disc / true
    # a polar grid over the disc: angle rho from its centre, azimuth psi
    rho = (np.arange(400) + 0.5) / 400 * radius
    psi = (np.arange(400) + 0.5) / 400 * 2 * math.pi
    rho, psi = np.meshgrid(rho, psi, indexing="ij")
    pts = np.stack([np.sin(rho) * np.cos(psi), np.sin(rho) * np.sin(psi), -np.cos(rho)], -1).reshape(-1, 3)
    dA = (np.sin(rho) * (radius / 400) * (2 * math.pi / 400)).reshape(-1) * held
    env = Environment("latlong", img)
    chain = prefilter_environment(env, size=32, levels=5)
    for level, r in zip(chain[1:], roughness_of_levels(5)[1:]):
        alpha = r * r
        n = level.shape[1]
        j = i = n // 2
        rdir = np.array(g.face_direction(5, 2 * (i + 0.5) / n - 1, 2 * (j + 0.5) / n - 1))
        c = np.clip(pts @ rdir, 0, 1)
        disc = (naive.ggx_d(np.sqrt((1 + c) / 2), alpha) * c * dA).sum()
        want = background + (radiance - background) * disc / normalisation(alpha)
        assert level[5, j, i, 0] == pytest.approx(want, rel=0.02), r


def _edge_pairs(n):
    """Index pairs ((f, j, i), (f2, j2, i2)) of texels that touch across a cube edge."""
    pairs = []
    for f in range(6):
        for j in range(n):
            for i in range(n):
                if 0 < i < n - 1 and 0 < j < n - 1:
                    continue
                for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                    ii, jj = i + di, j + dj
                    if 0 <= ii < n and 0 <= jj < n:
                        continue
                    d = g.face_direction(f, 2 * (ii + 0.5) / n - 1, 2 * (jj + 0.5) / n - 1)
                    f2, s2, t2 = g.direction_to_face(*d)
                    i2 = min(n - 1, int((s2 + 1) / 2 * n))
                    j2 = min(n - 1, int((t2 + 1) / 2 * n))
                    pairs.append(((f, j, i), (f2, j2, i2)))
    return pairs


def test_no_seams_across_cube_edges():
    img = _sky_sun(256, sun_ratio=300.0, radius_deg=4.0)
    env = Environment("latlong", img)
    chain = prefilter_environment(env, size=32, levels=5)
    w = luminance_weights(env.colour_space)
    for level in chain[1:]:
        n = level.shape[1]
        L = level @ w
        inside = max(np.abs(np.diff(L, axis=1)).max(), np.abs(np.diff(L, axis=2)).max())
        across = max(abs(L[a] - L[b]) for a, b in _edge_pairs(n))
        assert across <= 1.05 * inside, (n, across, inside)


def test_deterministic_for_any_thread_count():
    from envbake import threads
    env = Environment("latlong", _sky_sun(128))
    runs = []
    for count in (1, 2, 3):            # envbake's worker threads: other chunks of rows each
        threads.set_count(count)
        try:
            runs.append(prefilter_environment(env, size=32, levels=4))
        finally:
            threads.set_count(threads.default_count())
    for other in runs[1:]:
        assert all(x.tobytes() == y.tobytes() for x, y in zip(runs[0], other))


def test_prefilter_command_dds_exr_and_arrays(run, tmp_path):
    from envbake.io.dds import read_dds
    from envbake.io.images import read_image
    src = f"{DATA}/sky_sun.hdr"
    out = tmp_path / "spec.dds"
    r = run("prefilter", src, "-o", out, "--size", 32, "--pixel-format", "rgba32f")
    assert r.exit_code == 0, r.stderr
    dds = read_dds(out)
    assert dds.cube and len(dds.levels) == 3 and dds.levels[-1].shape[1] == 8
    exr = tmp_path / "spec.exr"
    assert run("prefilter", src, "-o", exr, "--size", 32, "--pixel-format", "rgba32f").exit_code == 0
    img = read_image(exr, all_levels=True)
    assert img.cube_env and img.attributes["envbake:levels"] == 3
    assert img.attributes["envbake:roughness"] == "0,0.5,1"
    # the EXR holds OpenEXR's faces: the definition evaluated at OpenEXR's texel directions
    from envbake.pipeline.inputs import load_environment
    env = load_environment(src)
    for m in (1, 2):
        n = dds.levels[m].shape[1]
        exr_faces = img.mips[0][m].reshape(6, n, n, 3)
        ref = naive.prefilter_brute_force("latlong", env.pixels, g.cube_directions(n, "exr"), (m / 2) ** 2)
        rel = np.abs(exr_faces - ref) / ref
        assert rel.mean() < 0.002 and rel.max() < 0.03, (m, rel.mean(), rel.max())
    arr = tmp_path / "probes.dds"
    assert run("prefilter", src, f"{DATA}/direction.exr", "-o", arr, "--size", 32,
               "--pixel-format", "rgba32f").exit_code == 0
    a = read_dds(arr)
    assert a.array_size == 2
    for m in range(3):
        np.testing.assert_array_equal(a.levels[m][:6], dds.levels[m])
    r = run("prefilter", src, "-o", out, "--size", 32, "--levels", 7)
    assert r.exit_code == 2 and "--levels 7" in r.stderr


def test_prefilter_options_clamp_source_size_formats(run, tmp_path):
    from envbake.io.dds import read_dds
    src = f"{DATA}/sky_sun.hdr"
    base = tmp_path / "base.dds"
    assert run("prefilter", src, "-o", base, "--size", 16, "--pixel-format", "rgba32f").exit_code == 0
    clamped = tmp_path / "clamped.dds"
    assert run("prefilter", src, "-o", clamped, "--size", 16, "--pixel-format", "rgba32f",
               "--clamp", 10).exit_code == 0
    a, b = read_dds(base), read_dds(clamped)
    assert b.levels[0][..., :3].max() <= 10.5 < a.levels[0][..., :3].max()
    assert b.levels[-1].mean() < a.levels[-1].mean()          # the sun's energy is clipped away
    small = tmp_path / "small_source.dds"
    assert run("prefilter", src, "-o", small, "--size", 16, "--source-size", 32,
               "--pixel-format", "rgba32f").exit_code == 0
    # a coarser source pyramid changes the sampled levels little
    np.testing.assert_allclose(read_dds(small).levels[1], a.levels[1], rtol=0.05)
    for fmt in ("r11g11b10f", "rgb9e5"):
        out = tmp_path / f"{fmt}.dds"
        assert run("prefilter", src, "-o", out, "--size", 16, "--pixel-format", fmt).exit_code == 0
        d = read_dds(out)
        assert d.format == fmt
        np.testing.assert_allclose(d.levels[1], a.levels[1][..., :3], rtol=0.02)
    legacy = tmp_path / "legacy.dds"
    assert run("prefilter", src, "-o", legacy, "--size", 16, "--dds-header", "legacy").exit_code == 0
    assert read_dds(legacy).legacy_header
    r = run("prefilter", src, "-o", tmp_path / "x.dds", "--size", 16, "--pixel-format", "rgb9e5",
            "--dds-header", "legacy")
    assert r.exit_code == 2 and "no D3DFMT code" in r.stderr
    r = run("prefilter", src, "-o", tmp_path / "x.hdr", "--size", 16)
    assert r.exit_code == 2 and ".dds, .ktx2 or .exr" in r.stderr
