"""The shaped and textured area lights' GLSL and HLSL in real clients: Mesa's OpenGL runs every
function of `envbake ltc --format glsl` for disks, ellipses, spheres, tubes and textured quads
against the library (the CPU twin), with the LTC tables and a light texture's chain uploaded
as a renderer would (linear, trilinear, clamp to edge); glslangValidator compiles the GLSL
(4.30 and ES 3.00, WebGL2's) and the HLSL."""
import math
import subprocess

import numpy as np
import pytest

import envbake
from envbake.io.dds import read_dds

from area_cases import light_axes
from clients import executable
from conftest import invoke
from gl_client import GL
from envbake.render.area_preview import light_pattern

ROWS = 7          # vec4 per case: (N, roughness), (V, f0), (P, kind), four shape rows
KINDS = ("disk", "sphere", "tube", "textured")

_HARNESS = """
layout(local_size_x = 16) in;
layout(std430, binding = 0) buffer Cases { vec4 data[]; };
layout(std430, binding = 1) buffer Results { vec4 result[]; };
uniform sampler2D ltc1;
uniform sampler2D ltc2;
uniform sampler2D lightTexture;
uniform int count;
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(count)) return;
    vec4 a = data[7u * i], b = data[7u * i + 1u], c = data[7u * i + 2u];
    vec4 d0 = data[7u * i + 3u], d1 = data[7u * i + 4u], d2 = data[7u * i + 5u], d3 = data[7u * i + 6u];
    int kind = int(c.w + 0.5);
    vec3 f0 = vec3(b.w);
    vec3 spec = vec3(0.0);
    vec3 irr = vec3(0.0);
    if (kind == 0) {
        spec = envbakeLtcDiskSpecular(ltc1, ltc2, a.xyz, b.xyz, c.xyz, a.w, f0, 1.0, d0.xyz, d1.xyz, d2.xyz);
        irr = vec3(envbakeDiskIrradiance(a.xyz, c.xyz, d0.xyz, d1.xyz, d2.xyz));
    } else if (kind == 1) {
        spec = envbakeLtcSphereSpecular(ltc1, ltc2, a.xyz, b.xyz, c.xyz, a.w, f0, 1.0, d0.xyz, d0.w);
        irr = vec3(envbakeSphereIrradiance(a.xyz, c.xyz, d0.xyz, d0.w));
    } else if (kind == 2) {
        spec = envbakeLtcLineSpecular(ltc1, ltc2, a.xyz, b.xyz, c.xyz, a.w, f0, 1.0, d0.xyz, d1.xyz, d0.w);
        irr = vec3(envbakeLineIrradiance(a.xyz, c.xyz, d0.xyz, d1.xyz, d0.w));
    } else {
        vec3 quad[4] = vec3[4](d0.xyz, d1.xyz, d2.xyz, d3.xyz);
        spec = envbakeLtcTexturedSpecular(ltc1, ltc2, lightTexture, a.xyz, b.xyz, c.xyz, a.w, f0, 1.0, quad);
        irr = envbakeTexturedIrradiance(lightTexture, a.xyz, c.xyz, quad);
    }
    result[2u * i] = vec4(spec, 0.0);
    result[2u * i + 1u] = vec4(irr, 0.0);
}
"""


def _frame(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q


def shape_cases(seed=5, per_kind=48):
    """[(kind, roughness, n, v, p, f0, shape)]: lights in front of random frames and positions,
    a third of them across the horizon; shape: (centre, u, v) / (centre, radius) / (p0, p1,
    radius) / quad (4, 3)."""
    rng = np.random.default_rng(seed)
    cases = []
    for kind in KINDS:
        for k in range(per_kind):
            q = _frame(rng)
            p = rng.normal(size=3)
            r = float(rng.uniform(0.05, 1.0))
            NoV = float(rng.uniform(0.1, 1.0))
            v = np.array([math.sqrt(1 - NoV * NoV), 0.0, NoV])
            d = np.array([-v[0], 0.0, v[2]]) + rng.normal(size=3) * 0.6
            if k % 3 == 0:
                d[2] = rng.uniform(-0.15, 0.15)                  # across the horizon
            d /= np.linalg.norm(d)
            c = d * rng.uniform(1.0, 3.0)
            e1, e2 = light_axes(rng, d)
            size = rng.uniform(0.15, 0.8)
            if kind == "disk":
                shape = (c, size * e1, size * rng.uniform(0.3, 1.0) * e2)
            elif kind == "sphere":
                shape = (c, size * 0.7)
            elif kind == "tube":
                # thin ones take the line integral, thick ones the rectangle (lighting/line.py)
                shape = (c - 1.5 * size * e1, c + 1.5 * size * e1, size * (0.003 if k % 4 < 2 else 0.15))
            else:
                shape = np.array([c - size * e1 - size * 0.6 * e2, c + size * e1 - size * 0.6 * e2,
                                  c + size * e1 + size * 0.6 * e2, c - size * e1 + size * 0.6 * e2])
            # into the random frame and position
            world = (lambda x: q @ x + p)
            if kind == "disk":
                shape = (world(shape[0]), q @ shape[1], q @ shape[2])
            elif kind == "sphere":
                shape = (world(shape[0]), shape[1])
            elif kind == "tube":
                shape = (world(shape[0]), world(shape[1]), shape[2])
            else:
                shape = shape @ q.T + p
            f0 = 0.04 if k % 2 else 1.0
            cases.append((kind, r, q @ [0.0, 0.0, 1.0], q @ v, p, f0, shape))
    return cases


def cpu(kind, r, n, v, p, f0, shape, tables, chain):
    """(specular RGB, irradiance RGB) from the library."""
    if kind == "disk":
        return (np.full(3, float(envbake.ltc_disk_shade(tables, n, v, r, *shape, f0=f0, position=p))),
                np.full(3, envbake.disk_irradiance(n, *shape, position=p)))
    if kind == "sphere":
        return (np.full(3, float(envbake.ltc_sphere_shade(tables, n, v, r, *shape, f0=f0, position=p))),
                np.full(3, envbake.sphere_irradiance(n, *shape, position=p)))
    if kind == "tube":
        return (np.full(3, float(envbake.ltc_line_shade(tables, n, v, r, *shape, f0=f0, position=p))),
                np.full(3, envbake.line_irradiance(n, *shape, position=p)))
    return (envbake.ltc_textured_shade(tables, chain, n, v, r, shape, f0=f0, position=p),
            envbake.textured_irradiance(chain, n, shape, position=p))


def _rows(kind, r, n, v, p, f0, shape):
    if kind == "disk":
        extra = [[*shape[0], 0], [*shape[1], 0], [*shape[2], 0], [0, 0, 0, 0]]
    elif kind == "sphere":
        extra = [[*shape[0], shape[1]], [0] * 4, [0] * 4, [0] * 4]
    elif kind == "tube":
        extra = [[*shape[0], shape[2]], [*shape[1], 0], [0] * 4, [0] * 4]
    else:
        extra = [[*x, 0] for x in shape]
    return [[*n, r], [*v, f0], [*p, KINDS.index(kind)], *extra]


@pytest.fixture(scope="module")
def gl():
    return GL()


@pytest.fixture(scope="module")
def chain_file(tmp_path_factory):
    """A light texture written by the command (rgba16f DDS), read back: what both sides use."""
    folder = tmp_path_factory.mktemp("light")
    from envbake.io.images import write_image
    write_image(folder / "light.exr", light_pattern(40, 24), "float")
    assert invoke("light-texture", folder / "light.exr", "-o", folder / "light.dds").exit_code == 0
    return [lv[0] for lv in read_dds(folder / "light.dds").levels]


def _upload_chain(gl, chain):
    g = gl.gl
    from OpenGL.raw.GL.VERSION.GL_1_0 import glTexImage2D
    import ctypes
    tex = g.glGenTextures(1)
    g.glBindTexture(g.GL_TEXTURE_2D, tex)
    g.glPixelStorei(g.GL_UNPACK_ALIGNMENT, 1)
    for m, level in enumerate(chain):
        data = np.ascontiguousarray(level, np.float32).tobytes()
        buf = (ctypes.c_ubyte * len(data)).from_buffer_copy(data)
        glTexImage2D(g.GL_TEXTURE_2D, m, g.GL_RGBA32F, level.shape[1], level.shape[0], 0, g.GL_RGBA,
                     g.GL_FLOAT, buf)
    for name, value in ((g.GL_TEXTURE_MIN_FILTER, g.GL_LINEAR_MIPMAP_LINEAR),
                        (g.GL_TEXTURE_MAG_FILTER, g.GL_LINEAR), (g.GL_TEXTURE_BASE_LEVEL, 0),
                        (g.GL_TEXTURE_MAX_LEVEL, len(chain) - 1),
                        (g.GL_TEXTURE_WRAP_S, g.GL_CLAMP_TO_EDGE), (g.GL_TEXTURE_WRAP_T, g.GL_CLAMP_TO_EDGE)):
        g.glTexParameteri(g.GL_TEXTURE_2D, name, value)
    assert g.glGetError() == g.GL_NO_ERROR
    return tex


def test_shape_glsl_in_the_driver_matches_the_library(gl, ltc64, chain_file):
    """Every new GLSL function, compiled by the driver, against the Python API on 48 random
    cases per shape (random frames and positions, a third across the horizon, F0 1 and 0.04)."""
    src = invoke("ltc", "--format", "glsl").stdout
    program = gl.ctx.compute_shader("#version 430\n" + src + _HARNESS)
    g = gl.gl
    textures = [gl.upload_2d(np.ascontiguousarray(t, np.float32).tobytes(), 64, 64, g.GL_RGBA32F,
                             g.GL_RGBA, g.GL_FLOAT) for t in ltc64] + [_upload_chain(gl, chain_file)]
    cases = shape_cases()
    rows = [row for case in cases for row in _rows(*case)]
    want = np.array([np.concatenate(cpu(*case, ltc64, chain_file)) for case in cases])
    data = gl.ctx.buffer(np.array(rows, np.float32).tobytes())
    out = gl.ctx.buffer(reserve=len(cases) * 32)
    data.bind_to_storage_buffer(0)
    out.bind_to_storage_buffer(1)
    for unit, (name, tex) in enumerate(zip(("ltc1", "ltc2", "lightTexture"), textures)):
        program[name] = unit
        g.glActiveTexture(g.GL_TEXTURE0 + unit)
        g.glBindTexture(g.GL_TEXTURE_2D, tex)
    program["count"] = len(cases)
    program.run((len(cases) + 15) // 16)
    gl.ctx.finish()
    got = np.frombuffer(out.read(), np.float32).reshape(len(cases), 2, 4)[:, :, :3].reshape(len(cases), 6)
    for tex in textures:
        gl.delete(tex)
    kinds = np.array([c[0] for c in cases])
    for kind in KINDS:
        sel = kinds == kind
        spec_tol = (0.02, 5e-4) if kind == "textured" else (0.01, 2e-4)
        np.testing.assert_allclose(got[sel, :3], want[sel, :3], rtol=spec_tol[0], atol=spec_tol[1],
                                   err_msg=f"{kind}: LTC specular")
        # float32: a thin tube's rectangle (across the horizon) has long edges that nearly
        # cancel: up to 3.2e-5 absolute on Mesa's llvmpipe (2 of 48 cases), as the specular's 2e-4
        irr_tol = {"textured": (0.02, 5e-4), "tube": (0.02, 5e-5)}.get(kind, (2e-3, 1e-6))
        np.testing.assert_allclose(got[sel, 3:], want[sel, 3:], rtol=irr_tol[0], atol=irr_tol[1],
                                   err_msg=f"{kind}: Lambert")
        significant = 1e-4 if kind == "tube" else 1e-3
        assert (want[sel, 0] > significant).sum() > 15 and (want[sel, 3] > significant).sum() > 15, kind


@pytest.mark.parametrize("language", ["glsl", "glsl-es", "hlsl"])
def test_shape_functions_compile_with_glslang(tmp_path, language):
    exe = executable("glslangValidator", "glslang-tools")
    src = invoke("ltc", "--format", "hlsl" if language == "hlsl" else "glsl").stdout
    calls = """
  o = vec4(envbakeLtcDiskSpecular(a, b, n, v, p, 0.5, f0, 1.0, vec3(0,0,2), vec3(1,0,0), vec3(0,1,0))
    + envbakeLtcSphereSpecular(a, b, n, v, p, 0.5, f0, 1.0, vec3(0,0,2), 0.5)
    + envbakeLtcLineSpecular(a, b, n, v, p, 0.5, f0, 1.0, vec3(-1,0,2), vec3(1,0,2), 0.1)
    + envbakeLtcTexturedSpecular(a, b, t, n, v, p, 0.5, f0, 1.0, q) + envbakeTexturedIrradiance(t, n, p, q),
    envbakeDiskIrradiance(n, p, vec3(0,0,2), vec3(1,0,0), vec3(0,1,0)) + envbakeSphereIrradiance(n, p, vec3(0,0,2), 0.5)
    + envbakeLineIrradiance(n, p, vec3(-1,0,2), vec3(1,0,2), 0.1));
"""
    if language != "hlsl":
        header = "#version 430\n" if language == "glsl" else \
            "#version 300 es\nprecision highp float;\nprecision highp int;\n"
        src = header + src + """
uniform sampler2D a; uniform sampler2D b; uniform sampler2D t; out vec4 o;
void main() { vec3 q[4] = vec3[4](vec3(1,1,2), vec3(-1,1,2), vec3(-1,-1,2), vec3(1,-1,2));
  vec3 n = vec3(0,0,1), v = vec3(0,0.6,0.8), p = vec3(0), f0 = vec3(0.04);""" + calls + "}\n"
        path, args = tmp_path / "shapes.frag", []
    else:
        hlsl_calls = """
  return float4(envbakeLtcDiskSpecular(a, b, s, n, v, p, 0.5, f0, 1.0, float3(0,0,2), float3(1,0,0), float3(0,1,0))
    + envbakeLtcSphereSpecular(a, b, s, n, v, p, 0.5, f0, 1.0, float3(0,0,2), 0.5)
    + envbakeLtcLineSpecular(a, b, s, n, v, p, 0.5, f0, 1.0, float3(-1,0,2), float3(1,0,2), 0.1)
    + envbakeLtcTexturedSpecular(a, b, s, t, s, n, v, p, 0.5, f0, 1.0, q) + envbakeTexturedIrradiance(t, s, n, p, q),
    envbakeDiskIrradiance(n, p, float3(0,0,2), float3(1,0,0), float3(0,1,0)) + envbakeSphereIrradiance(n, p, float3(0,0,2), 0.5)
    + envbakeLineIrradiance(n, p, float3(-1,0,2), float3(1,0,2), 0.1));
"""
        src += """
Texture2D a : register(t0); Texture2D b : register(t1); Texture2D t : register(t2);
SamplerState s : register(s0);
float4 main(float4 pos : SV_Position) : SV_Target {
  float3 q[4] = { float3(1,1,2), float3(-1,1,2), float3(-1,-1,2), float3(1,-1,2) };
  float3 n = float3(0,0,1), v = float3(0,0.6,0.8), p = float3(0,0,0), f0 = float3(0.04,0.04,0.04);""" \
            + hlsl_calls + "}\n"
        path, args = tmp_path / "shapes.hlsl", ["-V", "-D", "-e", "main", "-o", str(tmp_path / "s.spv")]
    path.write_text(src)
    r = subprocess.run([exe, *args, "-S", "frag", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
