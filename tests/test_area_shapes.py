"""Disk, ellipse, sphere and tube lights: Lambert's closed forms against cubature and Snyder's
formula to 1e-6; the LTC of each shape against brute force (tests/naive.py) beside the LTC
polygon integral of the same shape with the same tables (benchmarks/area_lights.py runs all
200 lights per shape; here a fifth); the exact cone integral against fine polygons; bad
shapes refused with one line."""
import math

import numpy as np
import pytest

import envbake
from envbake.lighting.polygon import ltc_terms

import area_cases
import naive
from conftest import invoke

N = np.array([0.0, 0.0, 1.0])
HEMISPHERE = np.array([[1e5, 1e5, 1], [-1e5, 1e5, 1], [-1e5, -1e5, 1], [1e5, -1e5, 1]], float)


def _random_ellipses(count=40, seed=4):
    """(normal, centre, u, v): random frames, a third of them across the horizon, some with
    conjugate (non-orthogonal) semi-axes."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        c = rng.normal(size=3) * 0.8 + n * (rng.uniform(-0.3, 0.1) if k % 3 == 0 else rng.uniform(0.3, 1))
        u = rng.normal(size=3) * 0.4
        v = np.cross(rng.normal(size=3), u)
        v *= rng.uniform(0.1, 0.6) / np.linalg.norm(v)
        if k % 4 == 0:
            v = v + 0.4 * u
        out.append((n, c, u, v))
    return out


def test_disk_and_sphere_lambert_exact_to_1e6():
    crossing = 0
    for n, c, u, v in _random_ellipses():
        ref = naive.disk_lambert(n, c, u, v)
        assert envbake.disk_irradiance(n, c, u, v) == pytest.approx(ref, rel=1e-6, abs=1e-12)
        ring = np.array([c + u * math.cos(t) + v * math.sin(t) for t in np.linspace(0, 2 * math.pi, 64)])
        crossing += (ring @ n).min() < 0 < (ring @ n).max()
        radius = 0.9 * np.linalg.norm(c) * (0.05 + 0.9 * (crossing % 7) / 7)
        assert envbake.sphere_irradiance(n, c, radius) == pytest.approx(
            naive.sphere_lambert_snyder(n, c, radius), rel=1e-6, abs=1e-12)
    assert crossing >= 8
    # from inside a sphere it is everywhere; a disk below the horizon or edge-on gives nothing
    assert envbake.sphere_irradiance(N, [0, 0, 0.1], 0.5) == 1.0
    assert envbake.disk_irradiance(N, [0, 0, -2], [1, 0, 0], [0, 1, 0]) == 0.0
    assert envbake.disk_irradiance(N, [0, 0, 2], [1, 0, 0], [0, 0, 1]) == pytest.approx(0.0, abs=1e-12)
    # a disk facing the point straight on: sin^2 of its half-angle
    assert envbake.disk_irradiance(N, [0, 0, 2], [1, 0, 0], [0, 1, 0]) == pytest.approx(0.2, rel=1e-12)


def test_ltc_of_a_disk_is_its_many_sided_polygon_in_the_limit(ltc64):
    """The closed-form cone integral against the polygon kernel's edge sum (other code) for a
    1024-gon of the same area, through the same tables and frame: the LTC is exact given them."""
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in ltc64)
    for r, NoV, shape in area_cases.shape_cases("disk", 40)[::2] + area_cases.shape_cases("sphere", 40)[::2]:
        kind = "disk" if len(shape) == 3 else "sphere"
        v = area_cases.view(NoV)
        got = float((envbake.ltc_disk_shade if kind == "disk" else envbake.ltc_sphere_shade)(ltc64, N, v, r, *shape))
        ff, magnitude, _ = ltc_terms(t1, t2, N, v, np.zeros(3), r, area_cases.polygon_of(kind, shape, 1024))
        assert got == pytest.approx(ff * magnitude, rel=2e-5, abs=1e-9)


def test_ltc_of_a_tube_is_the_rectangle_it_shows(ltc64):
    """Thick tubes are integrated as their rectangle exactly; thin ones along their middle line
    (to first order in the width: within 5e-4 here)."""
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in ltc64)
    along_the_line = 0
    for r, NoV, (p0, p1, radius) in area_cases.shape_cases("tube", 60):
        for scale in (1.0, 0.02, 0.002):
            shape = (p0, p1, radius * scale)
            v = area_cases.view(NoV)
            got = float(envbake.ltc_line_shade(ltc64, N, v, r, *shape))
            ff, magnitude, _ = ltc_terms(t1, t2, N, v, np.zeros(3), r, area_cases.polygon_of("tube", shape))
            assert got == pytest.approx(ff * magnitude, rel=5e-4, abs=1e-9)
            along_the_line += got != pytest.approx(ff * magnitude, rel=1e-12)
            lambert = envbake.polygon_irradiance(N, area_cases.polygon_of("tube", shape))
            assert envbake.line_irradiance(N, *shape) == pytest.approx(lambert, rel=5e-4, abs=1e-9)
    assert along_the_line >= 30                # both ways are exercised


@pytest.mark.parametrize("kind", ["disk", "sphere", "tube"])
def test_shapes_against_brute_force_no_worse_than_their_polygon(ltc64, kind):
    """Ten of the 200 lights in each roughness band: the shape's LTC against the brute force over the shape itself
    (a tube's side, ends dark), no worse in any roughness band than the LTC polygon integral
    (64-gon of the same area; a sphere's cap rim; the rectangle a tube shows the point)."""
    t1, t2 = (np.ascontiguousarray(t, np.float64) for t in ltc64)
    hits = {"disk": naive.ray_hits_ellipse, "sphere": naive.ray_hits_sphere,
            "tube": naive.ray_hits_tube_side}[kind]
    shade = {"disk": envbake.ltc_disk_shade, "sphere": envbake.ltc_sphere_shade,
             "tube": envbake.ltc_line_shade}[kind]
    albedo, rows = {}, []
    for r, NoV, shape in area_cases.per_band(area_cases.shape_cases(kind), 10):
        v = area_cases.view(NoV)
        ref = naive.shape_ggx(N, v, r * r, lambda d: hits(d, *shape), grid=256)
        got = float(shade(ltc64, N, v, r, *shape))
        ff, magnitude, _ = ltc_terms(t1, t2, N, v, np.zeros(3), r, area_cases.polygon_of(kind, shape))
        a = albedo.setdefault((r, NoV), naive.polygon_ggx(N, v, r * r, HEMISPHERE, grid=256))
        rows.append((r, abs(got - ref) / a, abs(ff * magnitude - ref) / a))
    shape_bands = area_cases.band_means([(r, e) for r, e, _ in rows])
    polygon_bands = area_cases.band_means([(r, p) for r, _, p in rows])
    for band, (error, cases) in shape_bands.items():
        assert cases >= 8
        assert error <= polygon_bands[band][0] * 1.02 + 1e-5, (kind, band, shape_bands, polygon_bands)
    assert np.mean([e for _, e, _ in rows]) < 0.03


def test_fresnel_and_rgb_f0(ltc64):
    """F0 t2.x + (F90 - F0) t2.y with RGB F0, as ltc_shade."""
    v = area_cases.view(0.6)
    white = float(envbake.ltc_disk_shade(ltc64, N, v, 0.4, [-0.5, 0, 1.5], [0.3, 0, 0], [0, 0.3, 0]))
    rgb = envbake.ltc_disk_shade(ltc64, N, v, 0.4, [-0.5, 0, 1.5], [0.3, 0, 0], [0, 0.3, 0],
                                 f0=[1.0, 0.5, 0.04])
    assert rgb.shape == (3,) and rgb[0] == pytest.approx(white) and rgb[0] > rgb[1] > rgb[2] > 0
    # a polygon and a sphere shaded with the same F0 scale the same way
    quad = area_cases.polygon_of("disk", (np.array([-0.5, 0, 1.5]), np.array([0.3, 0, 0]),
                                          np.array([0, 0.3, 0])), 16)
    ratio = envbake.ltc_shade(ltc64, N, v, 0.4, quad, f0=[1.0, 0.5, 0.04]) / float(
        envbake.ltc_shade(ltc64, N, v, 0.4, quad))
    np.testing.assert_allclose(rgb / white, ratio, rtol=1e-12)


def test_bad_shapes_are_value_errors(ltc64):
    v = area_cases.view(0.5)
    cases = [
        lambda: envbake.ltc_disk_shade(ltc64, N, v, 0.5, [0, 0, 2], [0, 0, 0], [0, 1, 0]),
        lambda: envbake.disk_irradiance(N, [0, 0, 2], [1, 0, 0], [2, 0, 0]),          # parallel axes
        lambda: envbake.sphere_irradiance(N, [0, 0, 2], 0.0),
        lambda: envbake.ltc_sphere_shade(ltc64, N, v, 0.5, [0, 0, 2], -1.0),
        lambda: envbake.line_irradiance(N, [0, 0, 2], [0, 0, 2], 0.1),
        lambda: envbake.ltc_line_shade(ltc64, N, v, 0.5, [0, 0, 2], [1, 0, 2], 0.0),
        lambda: envbake.disk_irradiance(N, [0, 0, float("nan")], [1, 0, 0], [0, 1, 0]),
    ]
    for call in cases:
        with pytest.raises(ValueError) as info:
            call()
        assert isinstance(info.value, envbake.ShapeError) and "\n" not in str(info.value)
    with pytest.raises(ValueError, match="zero-radius"):
        envbake.disk_irradiance(N, [0, 0, 2], [0, 0, 0], [0, 0, 0])


def test_cli_zero_sized_light_is_one_line_exit_2(tmp_path):
    out = tmp_path / "area.png"
    r = invoke("preview", "--area-light", "--light", "disk", "--light-size", 0, "-o", out, "--width", 96)
    assert r.exit_code == 2 and "zero-radius" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert not out.exists()
    r = invoke("preview", "--area-light", "--light", "disk", "--light-texture", tmp_path / "x.png", "-o", out)
    assert r.exit_code == 2 and "--light-texture" in r.stderr
