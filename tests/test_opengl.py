"""envbake's GPU files in a real OpenGL driver: uploaded as they are (face i to
GL_TEXTURE_CUBE_MAP_POSITIVE_X + i, every level), sampled with textureLod under seamless cube
filtering at face centres, edges, corners and random directions, at every lod and between;
compared with envbake's own CPU lookup. A wrong face, flip or level shows as errors of order 1
(the input is direction-coded); a deliberately flipped face is shown to fail."""
import math

import numpy as np
import pytest

from envbake.io.dds import read_dds
from envbake.io.ktx2 import read_ktx2
from envbake.lighting.specular_lookup import lut_lookup as _lut_lookup
from envbake.sphere.resample import pad_pyramid, sample_cube_trilinear

from conftest import DATA, invoke
from gl_client import GL, upload_file, walk_dds

TOLERANCE = 0.02      # colours of the direction-coded map span 0 .. 1


@pytest.fixture(scope="module")
def gl():
    return GL()


def query_directions(seed=0):
    """Face centres, edge midpoints, corners (slightly inside, to stay off exact ties) and
    random directions."""
    axes = np.eye(3)
    centres = np.concatenate([axes, -axes])
    edges = np.array([s * a + t * b for i, a in enumerate(axes) for b in axes[i + 1:]
                      for s in (1, -1) for t in (1, -1)])
    corners = np.array([[x, y, z] for x in (1, -1) for y in (1, -1) for z in (1, -1)], float)
    rng = np.random.default_rng(seed)
    random = rng.normal(size=(300, 3))
    d = np.concatenate([centres, edges * (1, 0.999, 1), corners * (1, 0.999, 0.998), random])
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def cpu_lookup(levels, dirs, lods):
    pyr = pad_pyramid([np.ascontiguousarray(lv[..., :3], np.float32) for lv in levels])
    return np.array([sample_cube_trilinear(*pyr, lod, *d) for d, lod in zip(dirs, lods)])


def compare_cube(gl, path, cube_index=0, levels=None):
    """Max |GPU - CPU| over RGB at every query and lod of a cube file."""
    if levels is None:
        d = (read_ktx2 if str(path).endswith(".ktx2") else read_dds)(path)
        levels = [lv[6 * cube_index:6 * cube_index + 6] for lv in d.levels]
    tex = upload_file(gl, path, cube_index)
    try:
        dirs = query_directions()
        lods = np.linspace(0, len(levels) - 1, 2 * len(levels) - 1)
        worst = 0.0
        for lod in lods:
            gpu = gl.sample_cube(tex, dirs, np.full(len(dirs), lod))[:, :3]
            cpu = cpu_lookup(levels, dirs, np.full(len(dirs), lod))
            worst = max(worst, float(np.abs(gpu - cpu).max()))
        return worst
    finally:
        gl.delete(tex)


@pytest.fixture(scope="module")
def bakes(tmp_path_factory):
    """Direction-coded cube maps of every DDS kind envbake writes."""
    folder = tmp_path_factory.mktemp("gl")
    src = f"{DATA}/direction.exr"
    files = {}
    for ext in ("dds", "ktx2"):
        for fmt in ("rgba16f", "rgba32f", "r11g11b10f", "rgb9e5", "bc6h"):
            files[f"{ext}-{fmt}"] = folder / f"spec_{fmt}.{ext}"
            assert invoke("prefilter", src, "-o", files[f"{ext}-{fmt}"], "--size", 32,
                          "--pixel-format", fmt).exit_code == 0
    files["irradiance"] = folder / "irr.dds"
    assert invoke("irradiance", src, "-o", files["irradiance"], "--size", 16).exit_code == 0
    files["convert"] = folder / "cube.dds"
    assert invoke("convert", src, "-o", files["convert"], "--layout", "cube", "--size", 32).exit_code == 0
    files["legacy"] = folder / "legacy.dds"
    assert invoke("prefilter", src, "-o", files["legacy"], "--size", 16, "--dds-header", "legacy").exit_code == 0
    files["array"] = folder / "array.dds"
    assert invoke("prefilter", src, f"{DATA}/sky_sun.hdr", "-o", files["array"], "--size", 16).exit_code == 0
    files["ktx2-irradiance"] = folder / "irr.ktx2"
    assert invoke("irradiance", src, "-o", files["ktx2-irradiance"], "--size", 16).exit_code == 0
    files["ktx2-array"] = folder / "array.ktx2"
    assert invoke("prefilter", src, f"{DATA}/sky_sun.hdr", "-o", files["ktx2-array"], "--size", 16).exit_code == 0
    return files


@pytest.mark.parametrize("kind", ["dds-rgba16f", "dds-rgba32f", "dds-r11g11b10f", "dds-rgb9e5",
                                  "irradiance", "convert", "legacy",
                                  "ktx2-rgba16f", "ktx2-rgba32f", "ktx2-r11g11b10f", "ktx2-rgb9e5",
                                  "ktx2-irradiance"])
def test_cube_maps_sample_in_opengl_as_envbake_reads_them(gl, bakes, kind):
    assert compare_cube(gl, bakes[kind]) < TOLERANCE, gl.renderer


@pytest.mark.parametrize("kind", ["array", "ktx2-array"])
def test_cube_map_arrays_sample_cube_by_cube(gl, bakes, kind):
    d = (read_ktx2 if kind.startswith("ktx2") else read_dds)(bakes[kind])
    for k in range(2):
        levels = [lv[6 * k:6 * k + 6] for lv in d.levels]
        scale = max(float(lv[..., :3].max()) for lv in levels)
        assert compare_cube(gl, bakes[kind], k, levels) < TOLERANCE * max(1.0, scale)


@pytest.mark.parametrize("ext", ["dds", "ktx2"])
def test_bc6h_cube_maps_sample_like_their_uncompressed_bake(gl, bakes, ext):
    """The driver decodes the BPTC blocks of every level; they agree with the rgba32f bake of
    the same input within BC6H's error (a wrong face or level would be off by order 1)."""
    levels = read_dds(bakes["dds-rgba32f"]).levels
    assert compare_cube(gl, bakes[f"{ext}-bc6h"], 0, levels) < 0.06


@pytest.mark.parametrize("face", range(6))
def test_a_flipped_face_fails(gl, bakes, face, tmp_path):
    """The comparison has teeth: the same file with one face flipped top to bottom in every
    level (as a wrong convention would store it) is off by order 1."""
    data = bytearray(open(bakes["dds-rgba32f"], "rb").read())
    _, width, _, levels, _ = walk_dds(bytes(data))
    pos = 148
    for f in range(6):
        for m, surfaces in enumerate(levels):
            n = surfaces.size(m)
            size = n * n * 16
            if f == face:
                rows = np.frombuffer(data[pos:pos + size], np.uint8).reshape(n, n * 16)
                data[pos:pos + size] = rows[::-1].tobytes()
            pos += size
    flipped = tmp_path / "flipped.dds"
    flipped.write_bytes(bytes(data))
    levels = [lv for lv in read_dds(bakes["dds-rgba32f"]).levels]     # what it should be
    assert compare_cube(gl, flipped, 0, levels) > 0.3


@pytest.mark.parametrize("fmt", ["rg16f", "rg32f"])
def test_the_lut_samples_at_nov_roughness(gl, tmp_path, run, fmt):
    out = tmp_path / "lut.dds"
    assert run("lut", "-o", out, "--size", 32, "--samples", 256, "--pixel-format", fmt).exit_code == 0
    tex = upload_file(gl, out)
    lut = read_dds(out).levels[0][0]
    rng = np.random.default_rng(1)
    uv = np.concatenate([rng.uniform(0, 1, (300, 2)), [[0.02, 0.5], [0.99, 0.01], [0.5, 0.98]]])
    gpu = gl.sample_2d(tex, uv)[:, :2]
    cpu = np.array([_lut_lookup(lut, NoV, r) for NoV, r in uv])
    gl.delete(tex)
    assert np.abs(gpu - cpu).max() < 2e-3
    # read with the axes swapped it would not agree: the test tells them apart
    transposed = np.array([_lut_lookup(lut, r, NoV) for NoV, r in uv])
    assert np.abs(gpu - transposed).max() > 0.05


def _cases_shader(functions, result_type, uniforms, body):
    """A compute shader running `body` per case of 7 vec4 (a, b, c and a quad's 4 vertices)."""
    return ("#version 430\n" + functions + f"""
layout(local_size_x = 16) in;
layout(std430, binding = 0) buffer Cases {{ vec4 data[]; }};     // per case: 7 vec4
layout(std430, binding = 1) buffer Results {{ {result_type} result[]; }};
{uniforms}
uniform int count;
void main() {{
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(count)) return;
    vec4 a = data[7u * i], b = data[7u * i + 1u], c = data[7u * i + 2u];
    vec3 quad[4] = vec3[4](data[7u * i + 3u].xyz, data[7u * i + 4u].xyz, data[7u * i + 5u].xyz,
                           data[7u * i + 6u].xyz);{body}
}}
""")


def _run_cases(gl, program, rows, result_bytes):
    """Run a compute shader over cases of 7 vec4 rows (binding 0; `count` uniform) and read
    back its float results (binding 1)."""
    data = np.array(rows, np.float32)
    count = len(data) // 7
    inp = gl.ctx.buffer(data.tobytes())
    out = gl.ctx.buffer(reserve=result_bytes)
    inp.bind_to_storage_buffer(0)
    out.bind_to_storage_buffer(1)
    program["count"] = count
    program.run((count + 15) // 16)
    gl.ctx.finish()
    return np.frombuffer(out.read(), np.float32)


def test_ltc_glsl_in_the_driver_matches_the_library(gl, ltc64, run):
    """`envbake ltc --format glsl` compiled by the driver, sampling the tables uploaded as
    textures (RGBA32F, linear, clamp to edge), agrees with envbake.ltc_shade and
    envbake.polygon_irradiance on the test rectangles."""
    import ltc_cases
    import envbake
    src = run("ltc", "--format", "glsl").stdout
    program = gl.ctx.compute_shader(_cases_shader(src, "vec4", "uniform sampler2D ltc1;\nuniform sampler2D ltc2;", """
    vec3 spec = envbakeLtcSpecular(ltc1, ltc2, a.xyz, b.xyz, c.xyz, a.w, vec3(b.w), 1.0, quad);
    result[i] = vec4(spec, envbakePolygonIrradiance(a.xyz, c.xyz, quad));"""))
    g = gl.gl
    textures = [gl.upload_2d(np.ascontiguousarray(t, np.float32).tobytes(), 64, 64, g.GL_RGBA32F,
                             g.GL_RGBA, g.GL_FLOAT) for t in ltc64]
    rng = np.random.default_rng(3)
    rows, want = [], []
    for r, NoV, kind, verts in ltc_cases.cases()[::3]:
        view = ltc_cases.view(NoV)
        # a random frame and position, so the shader's own frame construction is exercised
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        p = rng.normal(size=3)
        n, v, quad = q @ np.array([0, 0, 1.0]), q @ view, verts @ q.T + p
        f0 = 0.04 if len(rows) % 2 else 1.0
        rows += [[*n, r], [*v, f0], [*p, 0], *[[*x, 0] for x in quad]]
        want.append([float(envbake.ltc_shade(ltc64, n, v, r, quad, f0=f0, position=p)),
                     envbake.polygon_irradiance(n, quad, position=p)])
    count = len(want)
    program["ltc1"], program["ltc2"] = 0, 1
    for unit, tex in enumerate(textures):
        g.glActiveTexture(g.GL_TEXTURE0 + unit)
        g.glBindTexture(g.GL_TEXTURE_2D, tex)
    got = _run_cases(gl, program, rows, count * 16).reshape(count, 4)
    want = np.array(want)
    for tex in textures:
        gl.delete(tex)
    np.testing.assert_allclose(got[:, 3], want[:, 1], rtol=2e-3, atol=1e-6)      # Lambert, float32
    np.testing.assert_allclose(got[:, 0], want[:, 0], rtol=0.01, atol=2e-4)      # LTC specular
    assert count >= 60 and (want[:, 0] > 1e-3).sum() > 30


def test_phong_glsl_in_the_driver_matches_the_library(gl, run):
    """envbakePhongPolygon (from `envbake ltc --format glsl`) compiled by the driver agrees
    with envbake.phong_polygon on random quads, exponents 0 to 500, with and without the
    normal's cosine, within float32 rounding."""
    import envbake
    src = run("ltc", "--format", "glsl").stdout
    program = gl.ctx.compute_shader(_cases_shader(src, "float", "", """
    result[i] = envbakePhongPolygon(a.xyz, int(a.w), b.w > 0.5, b.xyz, c.xyz, quad);"""))
    rng = np.random.default_rng(11)
    rows, want = [], []
    for case in range(96):
        n = int(rng.choice([0, 1, 2, 7, 30, 120, 500]))
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        normal = axis + rng.normal(size=3) * 0.6
        normal /= np.linalg.norm(normal)
        p = rng.normal(size=3)
        centre = p + (axis + rng.normal(size=3) * min(0.5, 2 / math.sqrt(n + 1))) * rng.uniform(1, 3)
        u = np.cross(centre - p, rng.normal(size=3))
        u /= np.linalg.norm(u)
        v = np.cross((centre - p) / np.linalg.norm(centre - p), u)
        h, k = rng.uniform(0.2, 2.0, 2)
        quad = np.array([centre - h * u - k * v, centre + h * u - k * v, centre + h * u + k * v,
                         centre - h * u + k * v])
        with_normal = case % 2 == 1
        rows += [[*axis, n], [*normal, float(with_normal)], [*p, 0], *[[*x, 0] for x in quad]]
        want.append(envbake.phong_polygon(quad, axis, n, normal=normal if with_normal else None,
                                          position=p))
    got = _run_cases(gl, program, rows, len(want) * 4)
    want = np.array(want)
    scale = 2 * math.pi / (np.array(rows)[0::7, 3] + 1)    # the lobe's whole integral
    np.testing.assert_allclose(got, want, rtol=2e-3, atol=1e-5)
    assert (want > 1e-3 * scale).sum() > 60
