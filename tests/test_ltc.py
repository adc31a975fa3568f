"""Polygonal lights: Lambert's form factor and the LTC tables against brute force; the tables
read by three.js's shader math (re-implemented in numpy); the CLI and bake outputs."""
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import envbake
from envbake.io.images import read_image
from envbake.lighting import ltc as ltcmod
from envbake.lighting.lut import brdf_lut
from envbake.lighting.polygon import polygon_irradiance

import ltc_cases
import naive
from clients import executable

N = np.array([0.0, 0.0, 1.0])


def _random_polygons(seed=0, count=10):
    """Planar triangles and quads in front of random normals, half of them crossing the
    horizon."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        c = rng.normal(size=3) * 0.5 + n * (0.6 if k % 2 else 0.2)
        e1 = rng.normal(size=3)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(rng.normal(size=3), e1)
        e2 /= np.linalg.norm(e2)
        quad = np.array([c + 0.4 * e1 + 0.3 * e2, c - 0.4 * e1 + 0.3 * e2, c - 0.4 * e1 - 0.3 * e2,
                         c + 0.4 * e1 - 0.3 * e2])
        out += [(n, quad), (n, quad[:3])]
    return out


def test_lambert_form_factor_to_1e6_against_quadrature():
    crossing = 0
    for n, poly in _random_polygons():
        exact = polygon_irradiance(n, poly)
        ref = naive.polygon_lambert(n, poly)
        assert exact == pytest.approx(ref, rel=1e-6, abs=1e-12)
        crossing += (poly @ n).min() < 0 < (poly @ n).max()
    assert crossing >= 4
    # a polygon wholly below the horizon gives nothing, either winding gives the same
    below = np.array([[1, 0, -1], [0, 1, -1], [-1, 0, -1]], float)
    assert polygon_irradiance(N, below) == 0
    n, poly = _random_polygons()[0]
    assert polygon_irradiance(n, poly[::-1]) == pytest.approx(polygon_irradiance(n, poly), rel=1e-12)


def test_the_brute_force_reference_meets_an_analytic_albedo():
    hemisphere = np.array([[1e5, 1e5, 1], [-1e5, 1e5, 1], [-1e5, -1e5, 1], [1e5, -1e5, 1]], float)
    # GGX at alpha = 1 and NoV = 1 with height-correlated Smith: 1 - ln 2
    assert naive.polygon_ggx(N, N, 1.0, hemisphere, grid=512) == pytest.approx(1 - math.log(2), rel=1e-5)


def test_table_layout_magnitude_and_fresnel(ltc64):
    t1, t2 = ltc64
    assert t1.shape == t2.shape == (64, 64, 4) and t1.dtype == np.float32
    # normal incidence (row 0) is isotropic: M^-1 / (M^-1)_11 = diag(1, 1, m11), m11 ~ 2 alpha
    # for smooth lobes (Heitz's table: 2.0e-05, 5.04e-04, 2.02e-03 ...)
    np.testing.assert_allclose(t1[0, :, :3], [[1, 0, 0]] * 64, atol=1e-6)
    alpha = np.maximum((np.arange(64) / 63) ** 2, ltcmod.MIN_ALPHA)
    np.testing.assert_allclose(t1[0, 1:8, 3], 2 * alpha[1:8], rtol=0.05)
    # magnitude: 1 - ln 2 at roughness 1, NoV 1; the LUT's scale + bias and bias elsewhere
    assert t2[0, 63, 0] == pytest.approx(1 - math.log(2), rel=2e-4)
    lut = brdf_lut(size=64, samples=1 << 14)           # texel centres NoV (c+.5)/64, r (r+.5)/64
    for a, t in [(20, 30), (45, 10), (63, 50)]:
        x = t / 63
        NoV = 1 - x * x
        r = a / 63
        # compare with the LUT where its texel centres come closest
        c, rr = int(NoV * 64 - 0.5 + 0.5), int(r * 64 - 0.5 + 0.5)
        if abs((c + 0.5) / 64 - NoV) < 0.004 and abs((rr + 0.5) / 64 - r) < 0.004:
            assert t2[t, a, 0] == pytest.approx(lut[rr, c].sum(), abs=0.01)
    assert np.all(t2[..., 1] <= t2[..., 0]) and np.all(t2[..., 2] == 0)
    # the grazing row against brute force (the published table is 0.06 low there)
    hemisphere = np.array([[1e5, 1e5, 1], [-1e5, 1e5, 1], [-1e5, -1e5, 1], [1e5, -1e5, 1]], float)
    for a in (18, 63):
        alpha_a = max((a / 63) ** 2, ltcmod.MIN_ALPHA)
        v = [math.sin(ltcmod.MAX_THETA), 0, math.cos(ltcmod.MAX_THETA)]
        assert t2[63, a, 0] == pytest.approx(naive.polygon_ggx(N, v, alpha_a, hemisphere, grid=512),
                                             abs=2e-3)
    # the sphere form factor: max(z, 0) for a point-sized sphere (row 0), 1 at the zenith
    np.testing.assert_allclose(t2[0, :, 3], np.maximum(2 * np.arange(64) / 63 - 1, 0), atol=1e-6)


def _three_js_ltc(t1_table, t2_table, normal, view, position, rect, roughness, f0):
    """three.js's RE_Direct_RectArea_Physical (lights_physical_pars_fragment, bsdfs),
    written out in numpy: LTC_Uv, the bilinear texture lookup, mInv from t1, LTC_Evaluate
    with its edge-vector approximation and clipped-sphere form factor, Hill's Fresnel."""
    size = 64
    dotNV = min(max(normal @ view, 0), 1)
    uv = np.array([roughness, math.sqrt(1 - dotNV)]) * (size - 1) / size + 0.5 / size

    def texture(table):            # GL_LINEAR, clamp to edge, texel centres at (i + .5)/size
        fx, fy = uv * size - 0.5
        x0, y0 = int(math.floor(fx)), int(math.floor(fy))
        ax, ay = fx - x0, fy - y0
        at = lambda x, y: table[min(max(y, 0), size - 1), min(max(x, 0), size - 1)]   # noqa: E731
        return ((at(x0, y0) * (1 - ax) + at(x0 + 1, y0) * ax) * (1 - ay)
                + (at(x0, y0 + 1) * (1 - ax) + at(x0 + 1, y0 + 1) * ax) * ay)

    t1, t2 = texture(t1_table), texture(t2_table)
    mInv = np.array([[t1[0], 0, t1[2]], [0, 1, 0], [t1[1], 0, t1[3]]])   # GLSL mat3 columns
    fresnel = f0 * t2[0] + (1 - f0) * t2[1]
    v1, v2 = rect[1] - rect[0], rect[3] - rect[0]
    if np.cross(v1, v2) @ (position - rect[0]) < 0:
        return 0.0
    T1 = view - normal * (view @ normal)
    T1 /= np.linalg.norm(T1)
    T2 = -np.cross(normal, T1)
    mat = mInv @ np.stack([T1, T2, normal])
    coords = [(mat @ (p - position)) for p in rect]
    coords = [c / np.linalg.norm(c) for c in coords]

    def edge(a, b):
        x = a @ b
        y = abs(x)
        av = 0.8543985 + (0.4965155 + 0.0145206 * y) * y
        bv = 3.4175940 + (4.1616724 + y) * y
        v = av / bv
        ts = v if x > 0 else 0.5 / math.sqrt(max(1 - x * x, 1e-7)) - v
        return np.cross(a, b) * ts

    f = sum(edge(coords[i], coords[(i + 1) % 4]) for i in range(4))
    length = np.linalg.norm(f)
    ff = max((length * length + f[2]) / (length + 1), 0.0)
    return fresnel * ff


def test_three_js_shader_math_reads_our_tables(ltc64, tmp_path, run):
    """Our tables written as three.js loads them (ltc_1/ltc_2, float RGBA, row 0 first), read
    back from the files and shaded by three.js's math, agree with brute force where its own
    approximations (the clipped-sphere form factor) are good: lights above the horizon."""
    from envbake.pipeline.outputs import write_ltc
    assert write_ltc(tmp_path / "ltc.exr", ltc64) == (str(tmp_path / "ltc_1.exr"), str(tmp_path / "ltc_2.exr"))
    t1 = read_image(tmp_path / "ltc_1.exr").pixels
    t2 = read_image(tmp_path / "ltc_2.exr").pixels
    np.testing.assert_array_equal(t1, ltc64[0])
    errors = []
    for r, NoV, kind, verts in ltc_cases.cases()[::5]:
        if kind == "horizon" or NoV < 0.2:
            continue
        v = ltc_cases.view(NoV)
        # three.js lights shine down their local -z: order the corners counter-clockwise
        # as seen from the shaded point
        rect = verts if np.cross(verts[1] - verts[0], verts[3] - verts[0]) @ (-verts[0]) >= 0 else verts[::-1]
        got = _three_js_ltc(t1, t2, N, v, np.zeros(3), rect, r, 1.0)
        ref = naive.polygon_ggx(N, v, r * r, verts, grid=256)
        albedo = float(ltc64[1][int(round(math.sqrt(1 - NoV) * 63)), int(round(r * 63)), 0])
        errors.append(abs(got - ref) / albedo)
        if verts[:, 2].min() > 0.1 * np.linalg.norm(verts, axis=1).min():
            # clear of the horizon, three.js's form-factor approximation is close to exact
            assert got == pytest.approx(float(envbake.ltc_shade(ltc64, N, v, r, verts)), rel=0.02,
                                        abs=1e-3)
    assert len(errors) >= 15 and np.mean(errors) < 0.04, errors


def test_ltc_shading_against_brute_force(ltc64):
    """A fifth of the 200 rectangles (benchmarks/ run them all): the error as a fraction of
    the directional albedo stays small in every roughness band."""
    results = []
    hemisphere = np.array([[1e5, 1e5, 1], [-1e5, 1e5, 1], [-1e5, -1e5, 1], [1e5, -1e5, 1]], float)
    albedo = {}
    for r, NoV, kind, verts in ltc_cases.cases()[::5]:
        v = ltc_cases.view(NoV)
        ref = naive.polygon_ggx(N, v, r * r, verts, grid=384)
        if (r, NoV) not in albedo:
            albedo[r, NoV] = naive.polygon_ggx(N, v, r * r, hemisphere, grid=384)
        got = float(envbake.ltc_shade(ltc64, N, v, r, verts))
        results.append((r, kind, got, ref, albedo[r, NoV]))
    figures = ltc_cases.figures(results)
    for band, f in figures.items():
        assert f["albedo mean"] < 0.03 and f["energy"] < 0.25, (band, f)
    # Fresnel: F0 scales the magnitude term, the Fresnel term makes up the rest
    r, NoV, _, verts = ltc_cases.cases()[41]
    v = ltc_cases.view(NoV)
    f0 = 0.04
    got = float(envbake.ltc_shade(ltc64, N, v, r, verts, f0=f0))
    ref = naive.polygon_ggx(N, v, r * r, verts, grid=384, f0=f0)
    assert got == pytest.approx(ref, rel=0.1)


def _exe():
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    return exe if os.path.exists(exe) else shutil.which("envbake")


def test_ltc_command_outputs_and_determinism(tmp_path, run):
    for threads in ("1", "2"):
        r = subprocess.run([_exe(), "--threads", threads, "ltc", "-o", str(tmp_path / f"t{threads}.dds"),
                            "--size", "16"], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    for k in (1, 2):
        assert (tmp_path / f"t1_{k}.dds").read_bytes() == (tmp_path / f"t2_{k}.dds").read_bytes()
    from envbake.io.dds import read_dds
    d = read_dds(tmp_path / "t1_1.dds")
    assert d.format == "rgba32f" and d.levels[0].shape == (1, 16, 16, 4)
    assert run("ltc", "-o", tmp_path / "h.ktx2", "--size", 16, "--pixel-format", "rgba16f").exit_code == 0
    from envbake.io.ktx2 import read_ktx2
    k = read_ktx2(tmp_path / "h_2.ktx2")
    assert k.format == "rgba16f" and "magnitude" in k.key_values["envbake:kind"]
    r = run("ltc", "--format", "glsl")
    assert r.exit_code == 0 and "vec3 envbakeLtcSpecular(" in r.stdout
    r = run("ltc", "-o", tmp_path / "x.png")
    assert r.exit_code == 2 and ".dds, .ktx2 or .exr" in r.stderr


@pytest.mark.parametrize("language", ["glsl", "hlsl"])
def test_shader_code_compiles_with_glslang(tmp_path, run, language):
    """Khronos' reference compiler accepts both languages (the GLSL also runs in the OpenGL
    test)."""
    exe = executable("glslangValidator", "glslang-tools")
    src = run("ltc", "--format", language).stdout
    if language == "glsl":
        src = "#version 430\n" + src + """
uniform sampler2D a; uniform sampler2D b; out vec4 o;
void main() { vec3 q[4] = vec3[4](vec3(1,1,2), vec3(-1,1,2), vec3(-1,-1,2), vec3(1,-1,2));
  o = vec4(envbakeLtcSpecular(a, b, vec3(0,0,1), vec3(0,0.6,0.8), vec3(0), 0.5, vec3(0.04), 1.0, q),
           envbakePolygonIrradiance(vec3(0,0,1), vec3(0), q)
           + envbakePhongPolygon(vec3(0,0,1), 40, true, vec3(0,0.6,0.8), vec3(0), q)); }
"""
        path, args = tmp_path / "ltc.frag", []
    else:
        src += """
Texture2D t1 : register(t0); Texture2D t2 : register(t1); SamplerState s : register(s0);
float4 main(float4 pos : SV_Position) : SV_Target {
  float3 q[4] = { float3(1,1,2), float3(-1,1,2), float3(-1,-1,2), float3(1,-1,2) };
  return float4(envbakeLtcSpecular(t1, t2, s, float3(0,0,1), float3(0,0.6,0.8), float3(0,0,0), 0.5,
                float3(0.04,0.04,0.04), 1.0, q), envbakePolygonIrradiance(float3(0,0,1), float3(0,0,0), q)
                + envbakePhongPolygon(float3(0,0,1), 40, true, float3(0,0.6,0.8), float3(0,0,0), q));
}
"""
        path, args = tmp_path / "ltc.hlsl", ["-V", "-D", "-e", "main", "-o", str(tmp_path / "ltc.spv")]
    path.write_text(src)
    r = subprocess.run([exe, *args, "-S", "frag", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_bake_with_ltc(tmp_path, run):
    from conftest import DATA
    out = tmp_path / "b"
    assert run("bake", f"{DATA}/direction.exr", "-o", out, "--size", 16, "--lut-size", 8,
               "--lut-samples", 16, "--ltc", "--ltc-size", 8).exit_code == 0
    import json
    m = json.loads((out / "manifest.json").read_text())
    ltc = [o for o in m["outputs"] if o["kind"] == "ltc"][0]
    assert ltc["file"] == ["ltc_1.dds", "ltc_2.dds"] and ltc["size"] == 8
    assert (out / "ltc_1.dds").exists() and (out / "ltc_2.dds").exists()
