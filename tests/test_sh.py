import json
import math
import re

import numpy as np
import pytest

from envbake.sphere import geometry as g
from envbake.lighting import harmonics as sh
from envbake.sphere.resample import Source

import naive
from conftest import direction_coded


def _basis(bands):
    return lambda d: sh.sh_basis(bands, d)


def test_basis_matches_spec_constants():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    np.testing.assert_allclose(sh.sh_basis(3, d), naive.spec_sh3(d), rtol=2e-6, atol=1e-6)


@pytest.mark.parametrize("bands", [4, 8])
def test_basis_addition_theorem_and_orthonormality(bands):
    rng = np.random.default_rng(1)
    a = rng.normal(size=(50, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = rng.normal(size=(50, 3))
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    Ya, Yb = sh.sh_basis(bands, a), sh.sh_basis(bands, b)
    cos = (a * b).sum(1)
    for l in range(bands):
        ks = slice(l * l, (l + 1) ** 2)
        lhs = (Ya[:, ks] * Yb[:, ks]).sum(1)
        rhs = (2 * l + 1) / (4 * math.pi) * np.polynomial.legendre.legval(cos, [0] * l + [1])
        np.testing.assert_allclose(lhs, rhs, atol=1e-10)
    d, omega, _ = naive.latlong_texels(np.zeros((256, 512, 3)))
    Y = sh.sh_basis(bands, d)
    gram = Y.T @ (Y * omega[:, None])
    np.testing.assert_allclose(gram, np.eye(bands * bands), atol=2e-4)


def test_cosine_lobe_matches_numeric_projection():
    A = sh.cosine_lobe(8)
    assert A[:3] == pytest.approx([math.pi, 2 * math.pi / 3, math.pi / 4])
    t = np.linspace(0, math.pi, 20001)
    for l in range(8):
        P = np.polynomial.legendre.legval(np.cos(t), [0] * l + [1])
        numeric = 2 * math.pi * np.trapezoid(np.maximum(np.cos(t), 0) * P * np.sin(t), t)
        assert A[l] == pytest.approx(numeric, abs=1e-6)


@pytest.mark.parametrize("bands", [3, 5])
def test_projection_matches_naive_quadrature(bands):
    rng = np.random.default_rng(2)
    img = rng.uniform(0, 1, (32, 64, 3)).astype(np.float32)
    img[5, 9] = 5000
    got = sh.project(Source("latlong", img), bands)
    want = naive.sh_project(img, _basis(bands))
    assert np.abs(got - want).max() <= 1e-5 * np.abs(want[0]).max()
    # the basis in the naive projection is the SPEC's printed one for 3 bands
    if bands == 3:
        want3 = naive.sh_project(img, naive.spec_sh3)
        assert np.abs(got - want3).max() <= 1e-5 * np.abs(want3[0]).max()


def test_white_furnace():
    L = 2.0
    img = np.full((256, 512, 3), L, np.float32)
    c = sh.project(Source("latlong", img), 3)
    assert c[0] == pytest.approx([math.sqrt(4 * math.pi) * L] * 3, rel=1e-9)
    assert np.abs(c[1:]).max() < 1e-4 * c[0, 0]
    cube = sh.project(Source("cube", np.full((6, 32, 32, 3), L, np.float32)), 3)
    assert cube[0] == pytest.approx([math.sqrt(4 * math.pi) * L] * 3, rel=1e-9)
    assert np.abs(cube[1:]).max() < 1e-6
    irr = sh.evaluate_cube(sh.irradiance_coefficients(cube, {"kind": "none"}), 8)
    np.testing.assert_allclose(irr, L, rtol=1e-5)


def test_linear_environment_is_reproduced_exactly():
    a, b = 0.7, np.array([0.3, -0.2, 0.25])
    d = g.latlong_directions(512, 256)
    img = (a + d @ b)[..., None].repeat(3, -1).astype(np.float32)
    c = sh.project(Source("latlong", img), 3)
    irr = sh.evaluate_cube(sh.irradiance_coefficients(c, {"kind": "none"}), 16)
    n = g.cube_directions(16)
    want = a + (2.0 / 3.0) * (n @ b)
    np.testing.assert_allclose(irr[..., 0], want, atol=2e-4)


def _disc(direction, radius_deg, radiance, w=1024):
    d = g.latlong_directions(w, w // 2)
    img = np.zeros(d.shape, np.float32)
    img[d @ direction >= math.cos(math.radians(radius_deg))] = radiance
    return img


def test_small_disc_against_closed_form_lobe():
    direction = np.array([0.3, 0.8, -0.52])
    direction /= np.linalg.norm(direction)
    img = _disc(direction, 2.0, 1000.0)
    d, omega, L = naive.latlong_texels(img)
    energy = (L[:, 0] * omega).sum()            # radiance x solid angle actually in the map
    n = g.cube_directions(8)
    cosg = n @ direction
    # exact: a small disc lights like a point of the same energy, E/pi = energy cos+ / pi
    exact = sh.exact_irradiance(Source("latlong", img), 8, source_size=256)[..., 0]
    lit = cosg > 0.1
    np.testing.assert_allclose(exact[lit], energy * cosg[lit] / math.pi, rtol=0.02)
    assert np.abs(exact[cosg < -0.1]).max() == 0
    # SH, 3 bands: (energy/pi) sum_l A_l (2l+1)/(4pi) P_l(cos), the truncated lobe
    c = sh.project(Source("latlong", img), 3)
    got = sh.evaluate_cube(sh.irradiance_coefficients(c, {"kind": "none"}), 8)[..., 0]
    A = sh.cosine_lobe(3)
    want = sum(A[l] * (2 * l + 1) / (4 * math.pi) * np.polynomial.legendre.legval(cosg, [0] * l + [1])
               for l in range(3)) * energy / math.pi
    np.testing.assert_allclose(got, want, rtol=1e-3, atol=1e-3 * energy)


def test_sh_of_rotated_environment_is_rotated_sh():
    rng = np.random.default_rng(4)
    img = (rng.uniform(0, 1, (64, 128, 3)) + direction_coded(g.latlong_directions(128, 64))).astype(np.float32)
    rotated = np.roll(img, 128 // 4, axis=1)          # 90 degrees about +Y
    # env'(w) = env(R^-1 w) with R^-1 (x, y, z) = (z, y, -x), so L' = integral env(w) Y(R w)
    R = lambda v: np.stack([-v[..., 2], v[..., 1], v[..., 0]], -1)   # noqa: E731
    dirs = rng.normal(size=(400, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    M = np.linalg.lstsq(sh.sh_basis(3, dirs), sh.sh_basis(3, R(dirs)), rcond=None)[0]
    np.testing.assert_allclose(sh.project(Source("latlong", rotated), 3), M.T @ sh.project(Source("latlong", img), 3),
                               atol=1e-9)


def test_latlong_and_cube_inputs_agree():
    img = direction_coded(g.latlong_directions(512, 256))
    faces = direction_coded(g.cube_directions(128))
    np.testing.assert_allclose(sh.project(Source("cube", faces), 3), sh.project(Source("latlong", img), 3), atol=2e-4)


def test_exact_method_matches_brute_force():
    rng = np.random.default_rng(5)
    img = rng.uniform(0, 1, (32, 64, 3)).astype(np.float32)
    img[3, 40] = 300
    got = sh.exact_irradiance(Source("latlong", img), 4)
    want = naive.clamped_cosine_irradiance(img, g.cube_directions(4))
    np.testing.assert_allclose(got, want, rtol=1e-5)


def test_windows():
    assert sh.window_weights("hann", 1.0, 3) == pytest.approx([1, 0.75, 0.25])
    assert sh.window_weights("lanczos", 1.0, 3) == pytest.approx(
        [1, math.sin(math.pi / 3) / (math.pi / 3), math.sin(2 * math.pi / 3) / (2 * math.pi / 3)])
    assert sh.window_weights("sinc4", 3.0, 3) == pytest.approx([1, 0, 0])
    assert sh.window_weights("none", 5.0, 3) == pytest.approx([1, 1, 1])


def test_auto_window_makes_a_sun_sky_non_negative():
    from envbake.pipeline.inputs import load_environment
    from conftest import DATA
    env = load_environment(f"{DATA}/sky_sun.hdr")
    c = sh.project(env, 3)
    assert sh.min_irradiance(c, {"kind": "none"}) < 0         # plain SH rings below zero
    win = sh.auto_window(c)
    assert win["kind"] == "hann" and 0 < win["strength"] < 3
    irr = sh.evaluate_cube(sh.irradiance_coefficients(c, win), 32)
    assert irr.min() >= 0
    # plausible: the side facing the sun is brighter than the side away from it, and the
    # mean stays the sky's mean radiance (band 0 is never windowed)
    assert irr[0].mean() > 3 * irr[1].mean()
    assert c[0, 0] / math.sqrt(4 * math.pi) == pytest.approx(
        (irr * g.cube_solid_angles(32)[None, :, :, None]).sum((0, 1, 2))[0] / (4 * math.pi), rel=1e-3)
    # a slightly weaker window would ring negative: it is the weakest
    weaker = dict(win, strength=win["strength"] * 0.97)
    assert sh.min_irradiance(c, weaker) < 0


# ---------------------------------------------------------------- command line

def test_sh_json_schema(run, tmp_path):
    from conftest import DATA
    out = tmp_path / "sh.json"
    r = run("sh", f"{DATA}/direction.exr", "-o", out, "--window", "none")
    assert r.exit_code == 0, r.stderr
    d = json.loads(out.read_text())
    assert set(d) == {"envbake", "source", "bands", "basis", "window", "radiance", "irradiance"}
    assert d["bands"] == 3 and d["window"] == {"kind": "none"}
    assert len(d["radiance"]) == 9 and all(len(row) == 3 for row in d["radiance"])
    rad, irr = np.array(d["radiance"]), np.array(d["irradiance"])
    np.testing.assert_allclose(irr, ((sh.cosine_lobe(3) / math.pi)[sh.band_of(3)])[:, None] * rad)
    # direction-coded 0.5 + 0.5 w: L00 = 0.5 sqrt(4 pi), L11 (x) in red = 0.5 * 4pi/3 / 0.488603
    assert rad[0, 0] == pytest.approx(0.5 * math.sqrt(4 * math.pi), rel=1e-4)
    assert rad[3, 0] == pytest.approx(0.5 * 4 * math.pi / 3 * math.sqrt(3 / (4 * math.pi)), rel=2e-3)
    assert abs(rad[3, 1]) < 1e-3 and rad[1, 1] == pytest.approx(rad[3, 0], rel=2e-3)
    r = run("sh", f"{DATA}/direction.exr", "--bands", "8")
    d = json.loads(r.stdout)
    assert len(d["radiance"]) == 64 and d["bands"] == 8


@pytest.mark.parametrize("language", ["glsl", "hlsl"])
def test_shader_function_evaluates_the_stored_irradiance(run, language):
    from conftest import DATA
    r = run("sh", f"{DATA}/sky_sun.hdr", "--format", language, "--bands", "4")
    assert r.exit_code == 0
    src = r.stdout
    vec = "vec3" if language == "glsl" else "float3"
    assert f"{vec} envbakeIrradiance({vec} n)" in src
    # run the straight-line body as Python to check it against the library
    body = src[src.index("{") + 1: src.rindex("}")]
    py = re.sub(r"\bfloat (\w+) =", r"\1 =", body).replace(";", "")
    py = py.replace(f"{vec}(", "V(").replace("return max(V(0.0, 0.0, 0.0),", "result = np.maximum(0,")
    py = "\n".join(line.strip() for line in py.splitlines() if line.strip() and not line.strip().startswith("//"))
    py = re.sub(r"\n\s*\+", " +", py)
    coeffs = json.loads(run("sh", f"{DATA}/sky_sun.hdr", "--bands", "4").stdout)["irradiance"]
    for d in [(0, 1, 0), (0.6, 0.0, -0.8), (-0.36, -0.48, 0.8)]:
        class N:
            x, y, z = d
        scope = {"np": np, "V": lambda *a: np.array(a), "n": N}
        exec(py, scope)
        want = np.maximum(0, sh.sh_basis(4, np.array([d], float))[0] @ np.array(coeffs))
        np.testing.assert_allclose(scope["result"], want, rtol=1e-9, atol=1e-12)


def test_irradiance_command_sh_and_exact(run, tmp_path):
    from conftest import DATA
    from envbake.pipeline.inputs import load_environment
    n = g.cube_directions(16)
    want = 0.5 + (1.0 / 3.0) * n              # E/pi of 0.5 + 0.5 w
    for method in ("sh", "exact"):
        out = tmp_path / f"irr_{method}.exr"
        r = run("irradiance", f"{DATA}/direction.exr", "-o", out, "--size", 16, "--method", method,
                "--pixel-format", "rgba32f", "--window", "none")
        assert r.exit_code == 0, r.stderr
        env = load_environment(out)              # OpenEXR's faces, at OpenEXR's directions
        assert env.lattice == "exr"
        np.testing.assert_allclose(env.pixels, 0.5 + (1.0 / 3.0) * g.cube_directions(16, "exr"),
                                   atol=3e-3)
    js = tmp_path / "sh.json"
    run("sh", f"{DATA}/direction.exr", "-o", js, "--window", "none")
    out = tmp_path / "from_sh.dds"
    assert run("irradiance", "--sh", js, "-o", out, "--size", 16, "--pixel-format", "rgba32f").exit_code == 0
    np.testing.assert_allclose(load_environment(out).pixels, want, atol=3e-3)
    r = run("irradiance", "-o", out)
    assert r.exit_code == 2 and "give an input file" in r.stderr
