"""Multi-tap specular lookups: the stored tables (and that tools/fit_multitap.py reproduces
them), envbake.shade_environment against the brute-force definition (tests/naive.py), the
three GLSL functions in a real OpenGL driver against the Python ones, the files and the CLI."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import envbake
from envbake.lighting.multitap import GRID, LEVELS, TAP_COUNTS, assemble, dominant_mix_rows, load_table
from envbake.sphere.environment import Environment

from clients import REPO, real_hdri
from conftest import DATA, invoke
from naive import ggx_specular_brute_force


@pytest.mark.parametrize("K", TAP_COUNTS)
def test_stored_tables(K):
    table, record = load_table(K)
    assert table.shape == (GRID, GRID, K, 3) and record["levels"] == LEVELS
    ds, lod, w = table[..., 0], table[..., 1], table[..., 2]
    np.testing.assert_allclose(w.sum(axis=2), 1.0, atol=1e-5)
    assert (w >= 0).all() and (lod >= 0).all() and (lod <= LEVELS - 1).all()
    s = ds + dominant_mix_rows()[:, None, None]
    assert (s >= -0.2 - 1e-6).all() and (s <= 1.2 + 1e-6).all()
    # roughness 0 is a mirror: every tap at r (ds = 0 there), level 0
    assert np.all(ds[0] == 0.0) and np.all(lod[0] == 0.0)
    # the nodes that fell back hold the dominant direction exactly: ds = 0, lod = roughness (L - 1)
    keep = np.asarray(record["keep"], bool)
    roughness = np.arange(GRID) / (GRID - 1)
    assert np.all(ds[~keep] == 0.0)
    np.testing.assert_allclose(lod, np.where(keep[..., None], lod, (roughness * (LEVELS - 1))[:, None, None]),
                               atol=1e-6)
    # below roughness 0.1 every node is the dominant direction; a fifth or more keep their fit
    # (60, 78 and 72 of 256 for K = 2, 3, 4: docs/specular-lookups.md)
    assert not keep[:2].any() and keep.sum() >= GRID * GRID // 5, keep.astype(int)
    np.testing.assert_array_equal(np.round(assemble(np.asarray(record["fitted"]), keep), 6), table)


def test_the_fitting_script_reproduces_a_row():
    """Refits rows 0 .. 2 of the kernel-norm fit and re-measures the two validation decisions
    nearest the margin on their environments (tools/fit_multitap.py --check 2)."""
    r = subprocess.run([sys.executable, os.path.join(REPO, "tools", "fit_multitap.py"), "--check",
                        "2"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr


def test_fallen_back_nodes_read_the_dominant_direction():
    """Where every node around (n.v, roughness) fell back, the multi-tap lookup is the
    dominant lookup (to the weights' rounding), for every K; where nodes kept their fit, it is
    not."""
    rng = np.random.default_rng(3)
    env = Environment("latlong", rng.uniform(0, 1, (32, 64, 3)).astype(np.float32) ** 8 * 50)
    chain, lut = envbake.prefilter(env, size=32, levels=LEVELS), envbake.brdf_lut(size=32, samples=64)
    v = np.array([0.0, 0.0, 1.0])
    for K in TAP_COUNTS:
        table, record = load_table(K)
        keep = np.asarray(record["keep"], bool)
        cell_fell_back = ~(keep[:-1, :-1] | keep[1:, :-1] | keep[:-1, 1:] | keep[1:, 1:])
        cell_kept = keep[:-1, :-1] & keep[1:, :-1] & keep[:-1, 1:] & keep[1:, 1:]
        for cells, same in ((cell_fell_back, True), (cell_kept, False)):
            j, i = np.nonzero(cells)
            pick = rng.integers(0, j.size, 300)
            roughness = (j[pick] + rng.uniform(0, 1, 300)) / (GRID - 1)
            NoV = np.clip((i[pick] + rng.uniform(0, 1, 300)) / (GRID - 1), 0.01, 1)
            phi = rng.uniform(0, 2 * np.pi, 300)
            n = np.stack([np.sqrt(1 - NoV ** 2) * np.cos(phi), np.sqrt(1 - NoV ** 2) * np.sin(phi), NoV], 1)
            got = envbake.shade_environment(chain, lut, n, v, roughness, method="multitap", taps=K)
            want = envbake.shade_environment(chain, lut, n, v, roughness, method="dominant")
            if same:
                np.testing.assert_allclose(got, want, rtol=1e-5)
            else:
                assert np.abs(got - want).max() > 1e-3 * np.abs(want).max()


@pytest.fixture(scope="module")
def white():
    env = Environment("latlong", np.ones((64, 128, 3), np.float32))
    return envbake.prefilter(env, size=32, levels=LEVELS), envbake.brdf_lut(size=32, samples=256)


@pytest.mark.parametrize("method,taps", [("split-sum", None), ("dominant", None),
                                         ("multitap", 2), ("multitap", 4)])
def test_furnace(white, method, taps):
    """A white environment gives DFG1 (the LUT's scale + bias) by every method: the taps'
    weights sum to 1 and each tap reads 1."""
    chain, lut = white
    rng = np.random.default_rng(0)
    n = rng.normal(size=(200, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    v = np.array([0.0, 0.0, 1.0])
    n[:, 2] = np.abs(n[:, 2])
    r = rng.uniform(0, 1, 200)
    got = envbake.shade_environment(chain, lut, n, v, r, method=method, taps=taps)
    from envbake.lighting.specular_lookup import lut_lookup as _lut_lookup
    want = np.array([sum(_lut_lookup(lut, max(nz, 1e-4), rr)) for nz, rr in zip(n[:, 2], r)])
    np.testing.assert_allclose(got[:, 0], want, rtol=2e-3)


def _grazing_points(count, seed=0):
    rng = np.random.default_rng(seed)
    NoV = rng.uniform(0.02, 0.25, count)
    phi = rng.uniform(0, 2 * np.pi, count)
    s = np.sqrt(1 - NoV * NoV)
    # views around the horizon of a camera looking along -z at a sphere
    v = np.array([0.0, 0.0, 1.0])
    n = np.stack([s * np.cos(phi), s * np.sin(phi), NoV], axis=1)
    return n, v


@pytest.mark.parametrize("roughness", [0.2, 0.5, 0.8])
def test_multitap_follows_the_lobe_at_grazing_view(tmp_path_factory, roughness):
    """On a photographed HDRI at n.v < 0.25 the 2- and 4-tap lookups are never worse than the
    dominant direction (at roughness 0.2 the tables hold it), and from roughness 0.4 up nearer
    the definition, K = 4 by at least 40% (the benchmark has every band and HDRI)."""
    env = envbake.load_environment(real_hdri(tmp_path_factory, "lobby"))
    chain, lut = envbake.prefilter(env), envbake.brdf_lut()
    n, v = _grazing_points(200)
    ref = ggx_specular_brute_force("latlong", env.latlong(env.pixels.shape[1]), n,
                                   np.broadcast_to(v, n.shape), roughness)

    def error(method, taps=None):
        got = envbake.shade_environment(chain, lut, n, v, roughness, method=method, taps=taps)
        return np.abs(got - ref).sum() / ref.sum()
    split, dominant, k2, k4 = error("split-sum"), error("dominant"), error("multitap", 2), error("multitap", 4)
    assert k4 <= dominant * (1 + 1e-5) and k2 <= dominant * (1 + 1e-5), (split, dominant, k2, k4)
    if roughness >= 0.4:
        assert k4 <= 0.6 * dominant and k2 < dominant, (split, dominant, k2, k4)


# --------------------------------------------------------------------------- files, CLI, GPU

@pytest.fixture(scope="module")
def small_bake(tmp_path_factory):
    out = tmp_path_factory.mktemp("mt") / "b"
    r = invoke("bake", f"{DATA}/sky_sun.hdr", "-o", out, "--size", 64, "--levels", LEVELS,
               "--lut-size", 32, "--lut-samples", 256, "--multitap", 4, "-q")
    assert r.exit_code == 0, r.output
    return out


def test_bake_and_lut_write_the_table(small_bake, tmp_path):
    from envbake.io.dds import read_dds
    m = json.loads((small_bake / "manifest.json").read_text())
    rec = [o for o in m["outputs"] if o["kind"] == "multitap"][0]
    assert rec["file"] == "multitap4.dds" and rec["taps"] == 4 and rec["levels"] == LEVELS
    tex = read_dds(small_bake / "multitap4.dds").levels[0][0]
    assert tex.shape == (4 * GRID, GRID, 4)
    table, _ = load_table(4)
    np.testing.assert_array_equal(tex[GRID * 2:GRID * 3, :, :3], table[:, :, 2, :].astype(np.float32))
    r = invoke("lut", "-o", tmp_path / "l.exr", "--size", 8, "--samples", 16, "--multitap", 2)
    assert r.exit_code == 0 and (tmp_path / "l_multitap2.exr").exists()
    r = invoke("lut", "-o", tmp_path / "l.png", "--multitap", 2)
    assert r.exit_code == 2 and ".dds, .ktx2 or .exr" in r.stderr and not (tmp_path / "l.png").exists()
    r = invoke("bake", f"{DATA}/direction.exr", "-o", tmp_path / "x", "--levels", 5, "--multitap", 2)
    assert r.exit_code == 2 and "--levels 6" in r.stderr


def test_glsl_in_the_driver_matches_shade_environment(small_bake):
    """envbakeSpecular, envbakeSpecularDominant and envbakeSpecularMultitap (`envbake lut
    --format glsl`), compiled by the driver, sampling the bake's files as uploaded, agree with
    envbake.shade_environment."""
    from gl_client import GL, upload_file
    from test_opengl import _cases_shader, _run_cases
    from envbake.pipeline.inputs import read_cube_levels, read_table
    gl = GL()
    src = invoke("lut", "--format", "glsl").stdout
    program = gl.ctx.compute_shader(_cases_shader(
        src, "vec4", "uniform samplerCube prefiltered;\nuniform sampler2D brdfLut;\nuniform sampler2D taps;", f"""
    vec3 f0 = vec3(1.0);
    if (b.w < 0.5) result[i] = vec4(envbakeSpecular(prefiltered, brdfLut, {float(LEVELS)}, a.xyz, b.xyz, a.w, f0), 0.0);
    else if (b.w < 1.5) result[i] = vec4(envbakeSpecularDominant(prefiltered, brdfLut, {float(LEVELS)}, a.xyz, b.xyz, a.w, f0), 0.0);
    else result[i] = vec4(envbakeSpecularMultitap(prefiltered, brdfLut, taps, a.xyz, b.xyz, a.w, f0), 0.0);"""))
    textures = [upload_file(gl, small_bake / name) for name in ("specular.dds", "brdf_lut.dds", "multitap4.dds")]
    g = gl.gl
    for unit, (name, tex) in enumerate(zip(("prefiltered", "brdfLut", "taps"), textures)):
        program[name] = unit
        g.glActiveTexture(g.GL_TEXTURE0 + unit)
        g.glBindTexture(g.GL_TEXTURE_CUBE_MAP if unit == 0 else g.GL_TEXTURE_2D, tex)
    rng = np.random.default_rng(5)
    count = 240
    n = rng.normal(size=(count, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    v = rng.normal(size=(count, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v = np.where((np.sum(n * v, 1) < 0)[:, None], -v, v)          # the visible side
    r = rng.uniform(0, 1, count)
    method = np.arange(count) % 3
    rows = []
    for k in range(count):
        rows += [[*n[k], r[k]], [*v[k], method[k]], [0, 0, 0, 0], *[[0, 0, 0, 0]] * 4]
    got = _run_cases(gl, program, rows, count * 16).reshape(count, 4)[:, :3]
    for tex in textures:
        gl.delete(tex)
    chain, _ = read_cube_levels(small_bake / "specular.dds")
    lut = read_table(small_bake / "brdf_lut.dds")
    for m, name in enumerate(("split-sum", "dominant", "multitap")):
        sel = method == m
        want = envbake.shade_environment(chain, lut, n[sel], v[sel], r[sel], method=name, taps=4)
        np.testing.assert_allclose(got[sel], want, rtol=0.01, atol=0.01 * np.abs(want).max())


def test_preview_compares_the_methods(tmp_path, small_bake):
    out = tmp_path / "m.png"
    r = invoke("preview", f"{DATA}/sky_sun.hdr", "--compare-methods", "-o", out, "--width", 256)
    assert r.exit_code == 0, r.output
    from envbake.io.images import read_image
    assert read_image(out).pixels.shape[1] == 256
    five = tmp_path / "five"
    assert invoke("bake", f"{DATA}/direction.exr", "-o", five, "--size", 32, "--levels", 5,
                  "-q").exit_code == 0
    for args in (["--compare-methods"], ["--specular-method", "multitap"]):
        r = invoke("preview", five, "-o", tmp_path / "x.png", *args)
        assert r.exit_code == 2 and "6-level" in r.stderr and not (tmp_path / "x.png").exists()
