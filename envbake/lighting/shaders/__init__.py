"""GLSL / HLSL source that evaluates stored SH irradiance (E/pi) from a unit normal.

The basis is written out as straight-line code following the recurrences in sh.py, and each
coefficient is pre-multiplied by its normalisation (sqrt(2) K_lm), so the shader does one
multiply-add per coefficient.
"""
import math

from ..harmonics import normalisation


def _basis_lines(bands):
    """Lines computing float y_k = Q_l^m(z) Re/Im (x + iy)^m (no K); returns (lines, factors)
    with factors[k] the constant that multiplies y_k."""
    K = normalisation(bands)
    lines, factor = [], {}
    for m in range(bands):
        if m == 1:
            lines += ["float c1 = n.x;", "float s1 = n.y;"]
        elif m > 1:
            lines += [f"float c{m} = c{m-1} * n.x - s{m-1} * n.y;",
                      f"float s{m} = c{m-1} * n.y + s{m-1} * n.x;"]
        qmm = math.prod(range(1, 2 * m, 2)) if m else 1
        for l in range(m, bands):
            if l == m:
                lines.append(f"float q{l}_{m} = {float(qmm)!r};")
            elif l == m + 1:
                lines.append(f"float q{l}_{m} = {float(2 * m + 1)!r} * n.z * q{m}_{m};")
            else:
                a = (2 * l - 1) / (l - m)
                b = (l + m - 1) / (l - m)
                lines.append(f"float q{l}_{m} = {a!r} * n.z * q{l-1}_{m} - {b!r} * q{l-2}_{m};")
            base = l * l + l
            if m == 0:
                lines.append(f"float y{base} = q{l}_0;")
                factor[base] = float(K[l, 0])
            else:
                lines.append(f"float y{base + m} = q{l}_{m} * c{m};")
                lines.append(f"float y{base - m} = q{l}_{m} * s{m};")
                factor[base + m] = factor[base - m] = math.sqrt(2.0) * float(K[l, m])
    return lines, factor


def irradiance_function(coefficients, language="glsl", name="envbakeIrradiance"):
    """Source of `vec3 name(vec3 n)` (GLSL) / `float3 name(float3 n)` (HLSL) returning E/pi."""
    bands = int(round(math.sqrt(len(coefficients))))
    vec = "vec3" if language == "glsl" else "float3"
    lines, factor = _basis_lines(bands)
    terms = []
    for k in range(bands * bands):
        c = [float(v) * factor[k] for v in coefficients[k]]
        terms.append(f"{vec}({c[0]!r}, {c[1]!r}, {c[2]!r}) * y{k}")
    body = "\n".join("    " + ln for ln in lines)
    total = "\n        + ".join(terms)
    return (f"// envbake: irradiance E/pi (outgoing radiance of a white Lambertian surface) from\n"
            f"// {bands} SH bands; n is a unit world-space normal (right-handed, +Y up).\n"
            f"{vec} {name}({vec} n)\n{{\n{body}\n    return max({vec}(0.0, 0.0, 0.0),\n"
            f"        {total});\n}}\n")


_SPECULAR_GLSL = """\
// envbake: the specular of an environment bake for a GGX surface, three ways (README,
// "Specular lookups"). N, V: unit world-space vectors (right-handed, +Y up); levels: the
// chain's L; trilinear, seamless cube filtering; the BRDF LUT at (NoV, roughness) holds
// R = scale, G = bias.
// Split sum (Karis 2013): the chain in the reflected direction at lod = roughness (L - 1).
vec3 envbakeSpecular(samplerCube prefiltered, sampler2D brdfLut, float levels, vec3 N, vec3 V,
                     float roughness, vec3 f0)
{
    float NoV = max(dot(N, V), 1e-4);
    vec3 R = reflect(-V, N);
    vec2 ab = texture(brdfLut, vec2(NoV, roughness)).rg;
    return textureLod(prefiltered, R, roughness * (levels - 1.0)).rgb * (f0 * ab.x + ab.y);
}

// Dominant direction (Lagarde & de Rousiers 2014): the one lookup moved towards N.
vec3 envbakeSpecularDominant(samplerCube prefiltered, sampler2D brdfLut, float levels, vec3 N,
                             vec3 V, float roughness, vec3 f0)
{
    float NoV = max(dot(N, V), 1e-4);
    vec3 R = reflect(-V, N);
    float a = roughness * roughness;
    vec3 D = normalize(mix(N, R, (1.0 - a) * (sqrt(1.0 - a) + a)));
    vec2 ab = texture(brdfLut, vec2(NoV, roughness)).rg;
    return textureLod(prefiltered, D, roughness * (levels - 1.0)).rgb * (f0 * ab.x + ab.y);
}

// Multi-tap (envbake's fit): K lookups at normalize(mix(N, R, s_k)), lod_k, weight w_k, read
// from the taps table (`envbake lut --multitap K`): a G x KG texture, RGBA = (ds, lod, w, 0),
// s_k = ds + the dominant direction's mix factor, tap k in rows kG .. kG + G - 1, node (i, j)
// at NoV = i/(G-1), roughness = j/(G-1); linear filtering, clamp to edge. The lods are those
// of the chain the table was fitted for. Where the table holds the dominant direction (ds = 0,
// lod = roughness (L - 1)), this is envbakeSpecularDominant.
vec3 envbakeSpecularMultitap(samplerCube prefiltered, sampler2D brdfLut, sampler2D taps, vec3 N,
                             vec3 V, float roughness, vec3 f0)
{
    float NoV = max(dot(N, V), 1e-4);
    vec3 R = reflect(-V, N);
    vec2 ab = texture(brdfLut, vec2(NoV, roughness)).rg;
    vec2 size = vec2(textureSize(taps, 0));
    float G = size.x;
    int K = int(size.y / G + 0.5);
    vec2 node = clamp(vec2(NoV, roughness), 0.0, 1.0) * (G - 1.0) + 0.5;
    float a = roughness * roughness;
    float dominant = (1.0 - a) * (sqrt(1.0 - a) + a);
    vec3 sum = vec3(0.0);
    for (int k = 0; k < K; ++k) {
        vec3 tap = texture(taps, vec2(node.x / G, (node.y + float(k) * G) / size.y)).rgb;
        sum += tap.z * textureLod(prefiltered, normalize(mix(N, R, dominant + tap.x)), tap.y).rgb;
    }
    return sum * (f0 * ab.x + ab.y);
}
"""

_SPECULAR_HLSL_WORDS = (
    ("samplerCube prefiltered, sampler2D brdfLut, sampler2D taps",
     "TextureCube prefiltered, Texture2D brdfLut, Texture2D taps, SamplerState linearClamp"),
    ("samplerCube prefiltered, sampler2D brdfLut",
     "TextureCube prefiltered, Texture2D brdfLut, SamplerState linearClamp"),
    ("texture(brdfLut, vec2(NoV, roughness)).rg",
     "brdfLut.SampleLevel(linearClamp, float2(NoV, roughness), 0.0).rg"),
    ("textureLod(prefiltered, R, roughness * (levels - 1.0))",
     "prefiltered.SampleLevel(linearClamp, R, roughness * (levels - 1.0))"),
    ("textureLod(prefiltered, D, roughness * (levels - 1.0))",
     "prefiltered.SampleLevel(linearClamp, D, roughness * (levels - 1.0))"),
    ("vec2 size = vec2(textureSize(taps, 0));",
     "float2 size; taps.GetDimensions(size.x, size.y);"),
    ("texture(taps, vec2(node.x / G, (node.y + float(k) * G) / size.y))",
     "taps.SampleLevel(linearClamp, float2(node.x / G, (node.y + float(k) * G) / size.y), 0.0)"),
    ("textureLod(prefiltered, normalize(mix(N, R, dominant + tap.x)), tap.y)",
     "prefiltered.SampleLevel(linearClamp, normalize(lerp(N, R, dominant + tap.x)), tap.y)"),
    ("normalize(mix(N, R,", "normalize(lerp(N, R,"),
    ("vec3 sum = vec3(0.0);", "float3 sum = (float3)0.0;"),
    ("vec2", "float2"), ("vec3", "float3"))


def specular_function(language="glsl"):
    """GLSL (4.x / ES 3) or HLSL source of envbakeSpecular (split sum), envbakeSpecularDominant
    and envbakeSpecularMultitap: what lighting/specular_lookup.py computes on the CPU."""
    src = _SPECULAR_GLSL
    if language != "glsl":
        for a, b in _SPECULAR_HLSL_WORDS:
            src = src.replace(a, b)
    return src


# --------------------------------------------------------------------------- polygonal lights

_LTC_GLSL = """\
// envbake: polygonal lights (Heitz, Dupuy, Hill & Neubelt 2016, linearly transformed cosines)
// for GGX with height-correlated Smith, with the tables of `envbake ltc` ({size} x {size}):
// ltc1 = M^-1 / (M^-1)_11 as (x, y, z, w), ltc2 = (magnitude, Fresnel term, 0, sphere form
// factor), linear filtering, clamp to edge. Vertices are world positions in order (either
// winding: the lights are two-sided); results are for a light of unit radiance.

vec2 envbakeLtcUv(float NoV, float roughness)
{{
    return vec2(roughness, sqrt(1.0 - clamp(NoV, 0.0, 1.0))) * {scale} + {bias};
}}

// |F| of a polygon already in a frame whose z is the normal: clipped to z >= 0, its edges
// integrated exactly, sum acos(l_i . l_j) normalize(l_i x l_j).z / 2 pi.
float envbakeClippedFormFactor(vec3 p[4])
{{
    vec3 q[5];
    int count = 0;
    for (int i = 0; i < 4; ++i) {{
        vec3 a = p[i];
        vec3 b = p[(i + 1) % 4];
        if (a.z >= 0.0) {{ q[count] = a; count += 1; }}
        if ((a.z >= 0.0) != (b.z >= 0.0)) {{ q[count] = a + (a.z / (a.z - b.z)) * (b - a); count += 1; }}
    }}
    float sum = 0.0;
    for (int i = 0; i < count; ++i) {{
        vec3 a = normalize(q[i]);
        vec3 b = normalize(q[(i + 1) % count]);
        vec3 c = cross(a, b);
        float s = length(c);
        if (s > 1e-12) sum += c.z * acos(clamp(dot(a, b), -1.0, 1.0)) / s;
    }}
    return abs(sum) * {inv_two_pi};
}}

// Lambert: E / pi of a unit-radiance quad seen from P with normal N (any tangent frame).
float envbakePolygonIrradiance(vec3 N, vec3 P, vec3 quad[4])
{{
    vec3 T1 = normalize(cross(N, abs(N.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    vec3 T2 = cross(N, T1);
    vec3 p[4];
    for (int i = 0; i < 4; ++i) {{ vec3 d = quad[i] - P; p[i] = vec3(dot(d, T1), dot(d, T2), dot(d, N)); }}
    return envbakeClippedFormFactor(p);
}}

// GGX specular from a unit-radiance quad: the LTC form factor times F0 t2.x + (F90 - F0) t2.y.
vec3 envbakeLtcSpecular(sampler2D ltc1, sampler2D ltc2, vec3 N, vec3 V, vec3 P, float roughness,
                        vec3 f0, float f90, vec3 quad[4])
{{
    float NoV = clamp(dot(N, V), 0.0, 1.0);
    vec2 uv = envbakeLtcUv(NoV, roughness);
    vec4 t1 = texture(ltc1, uv);
    vec4 t2 = texture(ltc2, uv);
    mat3 Minv = mat3(vec3(t1.x, 0.0, t1.y), vec3(0.0, 1.0, 0.0), vec3(t1.z, 0.0, t1.w));
    vec3 T1 = V - N * dot(V, N);
    T1 = dot(T1, T1) > 1e-8 ? normalize(T1)
        : normalize(cross(N, abs(N.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    vec3 T2 = cross(N, T1);
    vec3 p[4];
    for (int i = 0; i < 4; ++i) {{
        vec3 d = quad[i] - P;
        p[i] = Minv * vec3(dot(d, T1), dot(d, T2), dot(d, N));
    }}
    return envbakeClippedFormFactor(p) * (f0 * t2.x + (vec3(f90) - f0) * t2.y);
}}
"""


_PHONG_GLSL = """\
// envbake: Phong over a unit-radiance quad, exactly (Arvo 1995, as lighting/phong.py): the
// integral over the quad seen from P of max(0, A.l)^n, times max(0, B.l) when withNormal
// (B the surface normal). Unit A and B; loops bounded by n (O(n) per call: for very high
// exponents, tabulate). (n + 1) / 2 pi times the first is what a Phong-prefiltered map holds.
int envbakeClipToHemisphere(inout vec3 q[6], int count, vec3 axis)
{{
    vec3 r[6];
    int k = 0;
    for (int i = 0; i < count; ++i) {{
        vec3 a = q[i];
        vec3 b = q[(i + 1) % count];
        float da = dot(a, axis);
        float db = dot(b, axis);
        if (da >= 0.0) {{ r[k] = a; k += 1; }}
        if ((da >= 0.0) != (db >= 0.0)) {{ r[k] = a + (da / (da - db)) * (b - a); k += 1; }}
    }}
    for (int i = 0; i < k; ++i) q[i] = r[i];
    return k;
}}

float envbakePhongPolygon(vec3 A, int n, bool withNormal, vec3 B, vec3 P, vec3 quad[4])
{{
    vec3 q[6];
    for (int i = 0; i < 4; ++i) q[i] = quad[i] - P;
    for (int i = 4; i < 6; ++i) q[i] = vec3(0.0, 0.0, 0.0);
    int count = 4;
    if (n > 0) count = envbakeClipToHemisphere(q, count, A);
    if (withNormal && count >= 3) count = envbakeClipToHemisphere(q, count, B);
    if (count < 3) return 0.0;
    for (int i = 0; i < count; ++i) q[i] = normalize(q[i]);
    float omega = 0.0;                        // signed solid angle (Van Oosterom & Strackee)
    for (int i = 1; i + 1 < count; ++i)
        omega += 2.0 * atan(dot(q[0], cross(q[i], q[i + 1])),
                            1.0 + dot(q[0], q[i]) + dot(q[i], q[i + 1]) + dot(q[i + 1], q[0]));
    float s = omega >= 0.0 ? 1.0 : -1.0;
    float am[6]; float bm[6]; float c2[6]; float x0[6]; float d0[6]; float x1[6]; float d1[6];
    float e1[6]; float eA[6]; float eB[6]; float w0[6]; float w1[6];
    for (int i = 0; i < 6; ++i) {{
        am[i] = 0.0; bm[i] = 0.0; c2[i] = 0.0; x0[i] = 0.0; d0[i] = 0.0; x1[i] = 0.0;
        d1[i] = 0.0; e1[i] = 0.0; eA[i] = 0.0; eB[i] = 0.0; w0[i] = 1.0; w1[i] = 1.0;
    }}
    for (int i = 0; i < count; ++i) {{
        vec3 p = q[i];
        vec3 c = cross(p, q[(i + 1) % count]);
        float len = length(c);
        if (len <= 1e-20) continue;
        vec3 m = c / len;
        vec3 t = cross(m, p);
        float theta = atan(len, dot(p, q[(i + 1) % count]));
        float a = dot(A, p);
        float b = dot(A, t);
        am[i] = dot(A, m);
        bm[i] = dot(B, m);
        c2[i] = a * a + b * b;
        x0[i] = a; d0[i] = b;
        x1[i] = a * cos(theta) + b * sin(theta);
        d1[i] = -a * sin(theta) + b * cos(theta);
        e1[i] = a * sin(theta) + b * (1.0 - cos(theta));     // E(1)
        eA[i] = theta;                                      // E(j - 1), from j = 1
    }}
    float tau2 = 0.0;                 // tau_(j-2)
    float tau1 = abs(omega);          // tau_(j-1)
    for (int j = 1; j <= n; ++j) {{
        float edge = 0.0;
        for (int i = 0; i < count; ++i) edge += am[i] * eA[i];
        float tau = (float(j - 1) * tau2 + s * edge) / float(j + 1);
        tau2 = tau1;
        tau1 = tau;
        for (int i = 0; i < count; ++i) {{
            float e = e1[i];
            if (j > 1) {{
                w1[i] *= x1[i];
                w0[i] *= x0[i];
                e = (float(j - 1) * c2[i] * eB[i] - (w1[i] * d1[i] - w0[i] * d0[i])) / float(j);
            }}
            eB[i] = eA[i];
            eA[i] = e;
        }}
    }}
    if (!withNormal) return max(tau1, 0.0);
    float edge = 0.0;
    for (int i = 0; i < count; ++i) edge += bm[i] * eA[i];
    return max((float(n) * dot(A, B) * tau2 + s * edge) / float(n + 2), 0.0);
}}
"""

_HLSL_WORDS = (("sampler2D ltc1, sampler2D ltc2", "Texture2D ltc1, Texture2D ltc2, SamplerState ltcSampler"),
               ("texture(ltc1, uv)", "ltc1.SampleLevel(ltcSampler, uv, 0.0)"),
               ("texture(ltc2, uv)", "ltc2.SampleLevel(ltcSampler, uv, 0.0)"),
               ("vec3(f90)", "(float3)f90"),
               ("vec2", "float2"), ("vec3", "float3"), ("vec4", "float4"))


def ltc_functions(language="glsl", size=64):
    """GLSL (4.x / ES 3) or HLSL source of the table lookup, Lambert's form factor of a quad
    and the LTC specular of a quad, as lighting/polygon.py computes them, and Phong over a
    quad (envbakePhongPolygon), as lighting/phong.py does; then the shaped and textured lights
    (lighting/shaders/shapes.py)."""
    from .shapes import shape_functions
    src = _LTC_GLSL.format(size=size, scale=repr((size - 1) / size), bias=repr(0.5 / size),
                           inv_two_pi=repr(1.0 / (2.0 * math.pi))) + "\n" + _PHONG_GLSL.format()
    if language == "glsl":
        return src + "\n" + shape_functions("glsl")
    src = src.replace("mat3 Minv = mat3(vec3(t1.x, 0.0, t1.y), vec3(0.0, 1.0, 0.0), vec3(t1.z, 0.0, t1.w));",
                      "float3x3 Minv = float3x3(t1.x, 0.0, t1.z, 0.0, 1.0, 0.0, t1.y, 0.0, t1.w);")
    src = src.replace("p[i] = Minv * vec3(dot(d, T1), dot(d, T2), dot(d, N));",
                      "p[i] = mul(Minv, vec3(dot(d, T1), dot(d, T2), dot(d, N)));")
    src = src.replace("omega += 2.0 * atan(", "omega += 2.0 * atan2(")
    src = src.replace("float theta = atan(len,", "float theta = atan2(len,")
    for a, b in _HLSL_WORDS:
        src = src.replace(a, b)
    return src + "\n" + shape_functions("hlsl")
