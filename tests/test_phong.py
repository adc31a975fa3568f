"""Phong over polygons (Arvo 1995): envbake.phong_polygon against adaptive cubature
(tests/naive.py), Lambert's form factor at exponent 0, closed forms at exponents up to 10,000."""
import math

import numpy as np
import pytest

import envbake
import naive

EXPONENTS = (1, 2, 3, 8, 31, 100, 400)


def _axes(seed=9):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=3), rng.normal(size=3)
    a /= np.linalg.norm(a)
    b = b - 0.5 * (b @ a) * a           # the normal within ~70 degrees of the axis
    return a, b / np.linalg.norm(b)


def _quads(count, seed=5, spread=1.0):
    """Random convex planar quads around the eye, centred within about `spread` radians of
    the axis of _axes: a rectangle of random size, turned and placed at random; the larger
    ones cross the horizon of the normal, of the axis or both."""
    rng = np.random.default_rng(seed)
    a, _ = _axes()
    quads = []
    for _ in range(count):
        centre = a + spread * rng.normal(size=3) / 2
        centre = centre / np.linalg.norm(centre) * rng.uniform(0.8, 3.0)
        u = np.cross(centre, rng.normal(size=3))
        u /= np.linalg.norm(u)
        v = np.cross(centre / np.linalg.norm(centre), u)
        h, k = rng.uniform(0.1, 2.5, 2)
        quads.append(np.array([centre - h * u - k * v, centre + h * u - k * v,
                               centre + h * u + k * v, centre - h * u + k * v]))
    return quads


def _wide(a, b):
    """Two large quads on planes tilted from the axis, holding its lobe and reaching past the
    horizons of the axis and of the normal."""
    out = []
    for tilt in (0.5, 1.1):
        w = np.cross(a, b)
        w /= np.linalg.norm(w)
        plane = math.cos(tilt) * a + math.sin(tilt) * np.cross(w, a)
        u = np.cross(plane, w)
        centre = a / (a @ plane)                    # the axis meets the plane here
        out.append(np.array([centre + s * 6 * u + t * 6 * w for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1))]))
    return out


def test_exponent_zero_with_a_normal_is_lambert():
    a, b = _axes()
    for quad in _quads(40):
        got = envbake.phong_polygon(quad, a, 0, normal=b)
        assert got == pytest.approx(math.pi * envbake.polygon_irradiance(b, quad), rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("exponent", EXPONENTS)
def test_axial_and_double_axis_moments_match_cubature(exponent):
    """Random quads near the lobe, many crossing a horizon, both windings: relative error
    <= 1e-6 of each value (or of 1e-9 of the lobe's whole integral, 2 pi / (n + 1))."""
    a, b = _axes()
    crossed = {"axis": 0, "normal": 0}
    scale = 2 * math.pi / (exponent + 1)
    spread = min(1.0, 3.0 / math.sqrt(exponent))         # the lobe narrows as 1/sqrt(n)
    for quad in _quads(10, seed=exponent, spread=spread) + _wide(a, b):
        for normal in (None, b):
            want = naive.phong_cubature(quad, a, exponent, normal)
            assert want > 1e-6 * scale or normal is not None
            for winding in (quad, quad[::-1]):
                got = envbake.phong_polygon(winding, a, exponent, normal=normal)
                assert got == pytest.approx(want, rel=1e-6, abs=1e-9 * scale), (exponent, normal)
        for name, axis in (("axis", a), ("normal", b)):
            d = quad @ axis
            crossed[name] += d.min() < 0 < d.max()
    assert crossed["axis"] >= 1 and crossed["normal"] >= 1, crossed     # the clipping is exercised


@pytest.mark.parametrize("exponent", [1000, 5000, 10000])
def test_high_exponents_are_stable(exponent):
    """A light filling the hemisphere of the axis: 2 pi/(n + 1), and 2 pi/(n + 2) with the
    cosine of the same axis, to 1e-9 (the recurrences lose nothing at high n); the normalised
    lobe of phong_shade sums to 1."""
    huge = np.array([[1e6, 1e6, 1], [-1e6, 1e6, 1], [-1e6, -1e6, 1], [1e6, -1e6, 1]], float)
    z = np.array([0.0, 0.0, 1.0])
    assert envbake.phong_polygon(huge, z, exponent) == pytest.approx(2 * math.pi / (exponent + 1), rel=1e-9)
    assert envbake.phong_polygon(huge, z, exponent, normal=z) == pytest.approx(
        2 * math.pi / (exponent + 2), rel=1e-9)
    assert envbake.phong_shade(z, z, exponent, huge) == pytest.approx(1.0, rel=1e-9)


def test_a_high_exponent_lobe_against_cubature():
    """n = 2000 on a small light straddling the lobe's peak, off-centre."""
    quad = np.array([[-0.02, -0.03, 1], [0.05, -0.03, 1], [0.05, 0.04, 1], [-0.02, 0.04, 1]], float)
    a = np.array([0.01, 0.005, 1.0])
    want = naive.phong_cubature(quad, a, 2000)
    assert envbake.phong_polygon(quad, a, 2000) == pytest.approx(want, rel=1e-6)


def test_bad_exponents_are_refused():
    quad = _quads(1)[0]
    for bad in (-1, 2.5, 10001):
        with pytest.raises(ValueError):
            envbake.phong_polygon(quad, [0, 0, 1], bad)


# --------------------------------------------------------------------------- --lobe phong

def _sky_with_sun():
    from test_prefilter import _sky_sun
    return _sky_sun(256)


def test_phong_chain_white_furnace():
    from envbake.sphere.environment import Environment
    env = Environment("latlong", np.full((64, 128, 3), 2.5, np.float32))
    for level in envbake.prefilter(env, size=32, lobe="phong"):
        np.testing.assert_allclose(level, 2.5, rtol=1e-5)


@pytest.mark.parametrize("source", ["sky", "forest"])
def test_phong_levels_against_brute_force(source, tmp_path_factory):
    """Every level (level 0 included: n = 2048) within 1% mean of the definition summed over
    every source texel (tests/naive.py), on the sky with a 30,000x sun and a photographed
    HDRI; the default exponents are cmft's phongbrdf mapping."""
    from envbake.lighting.specular import phong_exponents
    from envbake.sphere.environment import Environment
    from envbake.sphere.geometry import cube_directions
    from envbake.audit.measure import relative_errors
    if source == "sky":
        env = Environment("latlong", _sky_with_sun())
    else:
        from clients import real_hdri
        env = envbake.load_environment(real_hdri(tmp_path_factory, "forest"))
    chain = envbake.prefilter(env, size=64, lobe="phong")
    exponents = phong_exponents(len(chain))
    assert exponents[0] == 2048 and exponents[-1] == 2 and len(chain) == 4
    w = np.array([0.2126, 0.7152, 0.0722])
    for level, n in enumerate(exponents):
        m = chain[level].shape[1]
        dirs = cube_directions(m).reshape(-1, 3)[::7]
        ref = naive.phong_brute_force(env.kind, env.pixels, dirs, n, chunk=32)
        error = relative_errors(chain[level].reshape(-1, 3)[::7].astype(np.float64), ref, w).mean()
        assert error < 0.01, (source, level, n, error)


def test_phong_bake_passes_check_and_a_ggx_check_names_it(tmp_path, run):
    from conftest import DATA
    out = tmp_path / "phong"
    r = run("bake", f"{DATA}/sky_sun.hdr", "-o", out, "--size", "32", "--lobe", "phong",
            "--phong-exponents", "400,100,25", "-q")
    assert r.exit_code == 0, r.output
    import json
    record = [o for o in json.loads((out / "manifest.json").read_text())["outputs"]
              if o["kind"] == "specular"][0]
    assert record["lobe"] == "phong" and [lv["exponent"] for lv in record["levels"]] == [400, 100, 25]
    result = envbake.check(str(out), f"{DATA}/sky_sun.hdr", kind="specular")
    assert result.passed, [(f.level, f.mean) for f in result.figures]
    assert [f.label for f in result.figures] == ["n = 400", "n = 100", "n = 25"]
    # the same chain judged as a GGX file (no manifest): fails, and the lobe is named
    default = tmp_path / "default"
    assert run("bake", f"{DATA}/sky_sun.hdr", "-o", default, "--size", "32", "--lobe", "phong",
               "-q").exit_code == 0
    result = envbake.check(str(default / "specular.dds"), f"{DATA}/sky_sun.hdr", kind="specular")
    assert not result.passed
    assert any(f.options == "--lobe phong" for f in result.findings), result.findings


def test_phong_options_are_checked(tmp_path, run):
    from conftest import DATA
    r = run("prefilter", f"{DATA}/sky_sun.hdr", "-o", tmp_path / "s.dds", "--size", "32",
            "--lobe", "phong", "--phong-exponents", "10,5")
    assert r.exit_code == 2 and "one per level" in r.stderr
    r = run("prefilter", f"{DATA}/sky_sun.hdr", "-o", tmp_path / "s.dds", "--phong-exponents", "10,5")
    assert r.exit_code == 2 and "--lobe phong" in r.stderr
    r = run("prefilter", f"{DATA}/sky_sun.hdr", "-o", tmp_path / "s.dds", "--lobe", "phong",
            "--phong-exponents", "a,b")
    assert r.exit_code == 2
    assert not (tmp_path / "s.dds").exists()


def test_phong_chain_is_byte_identical_for_any_thread_count(tmp_path, run):
    from conftest import DATA
    for threads in ("1", "2"):
        r = run("--threads", threads, "prefilter", f"{DATA}/sky_sun.hdr", "-o",
                tmp_path / f"p{threads}.dds", "--size", "32", "--lobe", "phong")
        assert r.exit_code == 0, r.stderr
    assert (tmp_path / "p1.dds").read_bytes() == (tmp_path / "p2.dds").read_bytes()
