"""GLSL / HLSL of the shaped and textured area lights (`envbake ltc --format glsl|hlsl`):
line for line what lighting/ellipse.py, line.py and textured.py compute on the CPU, after the
polygon functions of shaders.py (they use envbakeLtcUv and envbakeClippedFormFactor)."""
import math

from ..line import THIN

_SHAPES_GLSL = """\
// envbake: disk, ellipse, sphere, tube and textured-quad lights of unit radiance (Heitz & Hill
// 2017; Heitz et al. 2016, section 5.3), with the same tables, frame and two-sided lights as
// envbakeLtcSpecular. Positions are world positions; the *Irradiance functions return E / pi.

float envbakeAtan2(float y, float x)
{
    return (x == 0.0 && y == 0.0) ? 0.0 : atan(y, x);
}

// The rows of the map from world vectors to the LTC's space (M^-1 times the shading frame).
void envbakeLtcRows(sampler2D ltc1, vec3 N, vec3 V, float roughness, out vec3 r0, out vec3 r1,
                    out vec3 r2)
{
    vec2 uv = envbakeLtcUv(clamp(dot(N, V), 0.0, 1.0), roughness);
    vec4 t1 = texture(ltc1, uv);
    vec3 T1 = V - N * dot(V, N);
    T1 = dot(T1, T1) > 1e-8 ? normalize(T1)
        : normalize(cross(N, abs(N.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    r0 = t1.x * T1 + t1.z * N;
    r1 = cross(N, T1);
    r2 = t1.y * T1 + t1.w * N;
}

// The rows of the normal's frame (Lambert).
void envbakeNormalRows(vec3 N, out vec3 r0, out vec3 r1, out vec3 r2)
{
    r0 = normalize(cross(N, abs(N.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    r1 = cross(N, r0);
    r2 = N;
}

vec3 envbakeLtcFresnel(sampler2D ltc2, vec3 N, vec3 V, float roughness, vec3 f0, float f90)
{
    vec2 uv = envbakeLtcUv(clamp(dot(N, V), 0.0, 1.0), roughness);
    vec4 t2 = texture(ltc2, uv);
    return f0 * t2.x + (vec3(f90, f90, f90) - f0) * t2.y;
}

vec3 envbakeMap(vec3 r0, vec3 r1, vec3 r2, vec3 d)
{
    return vec3(dot(r0, d), dot(r1, d), dot(r2, d));
}

// atan(sqrt z)/sqrt z (z > 0), atanh(sqrt -z)/sqrt -z (z < 0), 1 at 0
float envbakeH(float z)
{
    if (abs(z) < 1e-4) return 1.0 - z / 3.0 + z * z / 5.0;
    float s = sqrt(abs(z));
    return z > 0.0 ? atan(s) / s : 0.5 * log((1.0 + s) / (1.0 - s)) / s;
}

// The contour integral over the section (L1 cos s, L2 sin s, 1) of an elliptical cone whose
// eigenframe holds the normal as (n1, n2, n3), clipped to the horizon (lighting/ellipse.py).
float envbakeClippedCone(float L1, float L2, float n1, float n2, float n3)
{
    float A = 1.0 + L1 * L1;
    float B = 1.0 + L2 * L2;
    float sA = sqrt(A);
    float sB = sqrt(B);
    float R = sqrt(n1 * L1 * n1 * L1 + n2 * L2 * n2 * L2);
    if (n3 >= R) return n3 * L1 * L2 / (sA * sB);
    if (n3 <= -R) return 0.0;
    float sigma = envbakeAtan2(n2 * L2, n1 * L1);
    float beta = acos(clamp(-n3 / R, -1.0, 1.0));
    float s0 = sigma - beta;
    float s1 = sigma + beta;
    float sin0 = sin(s0), cos0 = cos(s0), sin1 = sin(s1), cos1 = cos(s1);
    float intCos = (sin1 * envbakeH((B - A) / A * sin1 * sin1) - sin0 * envbakeH((B - A) / A * sin0 * sin0)) / A;
    float intSin = -(cos1 * envbakeH((A - B) / B * cos1 * cos1) - cos0 * envbakeH((A - B) / B * cos0 * cos0)) / B;
    float phi = s1 - s0 + envbakeAtan2((sB - sA) * sin1 * cos1, sA * cos1 * cos1 + sB * sin1 * sin1)
              - envbakeAtan2((sB - sA) * sin0 * cos0, sA * cos0 * cos0 + sB * sin0 * sin0);
    float arc = -n1 * L2 * intCos - n2 * L1 * intSin + n3 * L1 * L2 * phi / (sA * sB);
    float ax = L1 * cos1, ay = L2 * sin1, bx = L1 * cos0, by = L2 * sin0;
    float crossN = (ay - by) * n1 + (bx - ax) * n2 + (ax * by - ay * bx) * n3;
    float chord = envbakeAtan2(crossN, ax * bx + ay * by + 1.0);
    return max(0.0, (arc + chord) * INV_TWO_PI);
}

// (1/pi) x the clamped cosine over the ellipse c + u cos t + v sin t seen from the origin, in
// a frame whose z is the normal, clipped to z >= 0.
float envbakeEllipseFormFactor(vec3 c, vec3 u, vec3 v)
{
    float detB = dot(c, cross(u, v));
    if (!(abs(detB) > 1e-7 * length(c) * length(u) * length(v))) return 0.0;
    float m00 = c.x * c.x - u.x * u.x - v.x * v.x;
    float m01 = c.x * c.y - u.x * u.y - v.x * v.y;
    float m02 = c.x * c.z - u.x * u.z - v.x * v.z;
    float m11 = c.y * c.y - u.y * u.y - v.y * v.y;
    float m12 = c.y * c.z - u.y * u.z - v.y * v.z;
    float m22 = c.z * c.z - u.z * u.z - v.z * v.z;
    float q = (m00 + m11 + m22) / 3.0;
    float off = m01 * m01 + m02 * m02 + m12 * m12;
    float p = sqrt(((m00 - q) * (m00 - q) + (m11 - q) * (m11 - q) + (m22 - q) * (m22 - q) + 2.0 * off) / 6.0);
    float m3 = q;
    if (p > 0.0) {
        float b00 = (m00 - q) / p, b11 = (m11 - q) / p, b22 = (m22 - q) / p;
        float b01 = m01 / p, b02 = m02 / p, b12 = m12 / p;
        float r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
                         + b02 * (b01 * b12 - b11 * b02));
        m3 = q + 2.0 * p * cos(acos(clamp(r, -1.0, 1.0)) / 3.0);
    }
    float trace = 3.0 * q;
    float minors = m00 * m11 - m01 * m01 + m00 * m22 - m02 * m02 + m11 * m22 - m12 * m12;
    for (int i = 0; i < 2; ++i) {
        float f = ((m3 - trace) * m3 + minors) * m3 - detB * detB;
        float slope = (3.0 * m3 - 2.0 * trace) * m3 + minors;
        if (slope != 0.0) m3 -= f / slope;
    }
    if (!(m3 > 0.0)) return 0.0;
    vec3 r0 = vec3(m00 - m3, m01, m02);
    vec3 r1 = vec3(m01, m11 - m3, m12);
    vec3 r2 = vec3(m02, m12, m22 - m3);
    vec3 a = cross(r0, r1);
    vec3 b = cross(r0, r2);
    vec3 d = cross(r1, r2);
    float la = dot(a, a), lb = dot(b, b), ld = dot(d, d);
    if (lb > la && lb >= ld) { a = b; la = lb; } else if (ld > la) { a = d; la = ld; }
    if (!(la > 0.0)) return 0.0;
    vec3 e3 = a * ((dot(a, c) < 0.0 ? -1.0 : 1.0) / sqrt(la));
    float sgn = e3.z >= 0.0 ? 1.0 : -1.0;
    float ka = -1.0 / (sgn + e3.z);
    float kb = e3.x * e3.y * ka;
    vec3 p1 = vec3(1.0 + sgn * e3.x * e3.x * ka, sgn * kb, -sgn * e3.x);
    vec3 p2 = vec3(kb, sgn + e3.y * e3.y * ka, -e3.y);
    vec2 c2 = vec2(dot(p1, c), dot(p2, c));
    vec2 u2 = vec2(dot(p1, u), dot(p2, u));
    vec2 v2 = vec2(dot(p1, v), dot(p2, v));
    float n00 = c2.x * c2.x - u2.x * u2.x - v2.x * v2.x;
    float n01 = c2.x * c2.y - u2.x * u2.y - v2.x * v2.y;
    float n11 = c2.y * c2.y - u2.y * u2.y - v2.y * v2.y;
    float mean = 0.5 * (n00 + n11);
    float radius = sqrt(0.25 * (n00 - n11) * (n00 - n11) + n01 * n01);
    float theta = 0.5 * envbakeAtan2(2.0 * n01, n00 - n11);
    float L1 = sqrt(max(0.0, -(mean + radius)) / m3);
    float L2 = sqrt(max(0.0, -(mean - radius)) / m3);
    float ct = cos(theta), st = sin(theta);
    return envbakeClippedCone(L1, L2, ct * p1.z + st * p2.z, -st * p1.z + ct * p2.z, e3.z);
}

float envbakeEllipseIn(vec3 r0, vec3 r1, vec3 r2, vec3 P, vec3 centre, vec3 axisU, vec3 axisV)
{
    return envbakeEllipseFormFactor(envbakeMap(r0, r1, r2, centre - P), envbakeMap(r0, r1, r2, axisU),
                                    envbakeMap(r0, r1, r2, axisV));
}

// A sphere as its tangent circle: the disk facing P that spans the cap; 1 inside it.
float envbakeSphereIn(vec3 r0, vec3 r1, vec3 r2, vec3 P, vec3 centre, float radius)
{
    vec3 dv = centre - P;
    float d2 = dot(dv, dv);
    if (d2 <= radius * radius) return 1.0;
    float k = 1.0 - radius * radius / d2;
    float rho = radius * sqrt(k);
    vec3 w = dv / sqrt(d2);
    float sgn = w.z >= 0.0 ? 1.0 : -1.0;
    float ka = -1.0 / (sgn + w.z);
    float kb = w.x * w.y * ka;
    vec3 u = rho * vec3(1.0 + sgn * w.x * w.x * ka, sgn * kb, -sgn * w.x);
    vec3 v = rho * vec3(kb, sgn + w.y * w.y * ka, -w.y);
    return envbakeEllipseIn(r0, r1, r2, P, P + k * dv, u, v);
}

// (1/pi) x the clamped cosine over a thin ribbon of `width` along a -> b facing the origin,
// clipped to z >= 0 (Heitz & Hill 2017, eq. 9-11; lighting/line.py).
float envbakeLineFormFactor(vec3 a, vec3 b, float width)
{
    if (a.z <= 0.0 && b.z <= 0.0) return 0.0;
    if (a.z < 0.0) a = a + (a.z / (a.z - b.z)) * (b - a);
    else if (b.z < 0.0) b = b + (b.z / (b.z - a.z)) * (a - b);
    vec3 w = b - a;
    float len = length(w);
    if (!(len > 0.0)) return 0.0;
    w = w / len;
    float la = dot(a, w);
    float lb = la + len;
    vec3 po = a - la * w;
    float d = length(po);
    if (!(d > 0.0)) return 0.0;
    float d2 = d * d;
    float fa = po.z * (la / (d * (d2 + la * la)) + atan(la / d) / d2) + w.z * la * la / (d * (d2 + la * la));
    float fb = po.z * (lb / (d * (d2 + lb * lb)) + atan(lb / d) / d2) + w.z * lb * lb / (d * (d2 + lb * lb));
    return max(0.0, width * (fb - fa) * INV_TWO_PI);
}

// A tube (the side of the cylinder of `radius` around p0 -> p1, its ends dark) as the rectangle
// it shows P: the line integral where it is thin in the mapped space, else the rectangle's edge
// integral; ltc: the rows are the LTC's, the ribbon's width follows M^-1.
float envbakeTubeIn(vec3 r0, vec3 r1, vec3 r2, bool ltc, vec3 P, vec3 p0, vec3 p1, float radius)
{
    vec3 a = p0 - P;
    vec3 b = p1 - P;
    vec3 w = normalize(b - a);
    vec3 f = a - dot(a, w) * w;
    float D2 = dot(f, f);
    if (D2 <= radius * radius) return 0.0;
    float k = radius * radius / D2;
    float width = 2.0 * radius * sqrt(1.0 - k);
    vec3 o = normalize(cross(w, f));
    if (ltc) {
        vec3 c0 = cross(r1, r2);
        vec3 c1 = cross(r2, r0);
        vec3 c2 = cross(r0, r1);
        width *= abs(dot(r0, c0)) / length(vec3(dot(c0, o), dot(c1, o), dot(c2, o)));
    }
    a = a - k * f;
    b = b - k * f;
    vec3 qa = envbakeMap(r0, r1, r2, a);
    vec3 qb = envbakeMap(r0, r1, r2, b);
    vec3 e = qb - qa;
    float t = clamp(-dot(qa, e) / dot(e, e), 0.0, 1.0);
    float halfWidth = radius * sqrt(1.0 - k);
    if (qa.z > 0.0 && qb.z > 0.0
        && 2.0 * halfWidth * length(envbakeMap(r0, r1, r2, o)) < THIN * length(qa + t * e))
        return envbakeLineFormFactor(qa, qb, width);
    vec3 p[4];
    p[0] = envbakeMap(r0, r1, r2, a + halfWidth * o);
    p[1] = envbakeMap(r0, r1, r2, b + halfWidth * o);
    p[2] = envbakeMap(r0, r1, r2, b - halfWidth * o);
    p[3] = envbakeMap(r0, r1, r2, a - halfWidth * o);
    return envbakeClippedFormFactor(p);
}

// (u, v) of x in the planar quad q: x = (1-u)(1-v) q0 + u(1-v) q1 + u v q2 + (1-u) v q3.
vec2 envbakeBilinearCoordinates(vec3 q[4], vec3 x)
{
    vec3 e = q[1] - q[0];
    vec3 f = q[3] - q[0];
    vec3 ax = normalize(e);
    vec3 ay = normalize(cross(cross(e, f), ax));
    vec2 e2 = vec2(dot(e, ax), dot(e, ay));
    vec2 f2 = vec2(dot(f, ax), dot(f, ay));
    vec2 c2 = vec2(dot(q[2] - q[0], ax), dot(q[2] - q[0], ay));
    vec2 h2 = vec2(dot(x - q[0], ax), dot(x - q[0], ay));
    vec2 g2 = c2 - e2 - f2;
    float k2 = g2.x * f2.y - g2.y * f2.x;
    float k1 = e2.x * f2.y - e2.y * f2.x + h2.x * g2.y - h2.y * g2.x;
    float k0 = h2.x * e2.y - h2.y * e2.x;
    float va, vb;
    if (abs(k2) <= 1e-7 * abs(k1)) {
        va = -k0 / k1;
        vb = va;
    } else {
        float disc = sqrt(max(k1 * k1 - 4.0 * k0 * k2, 0.0));
        float r = -0.5 * (k1 + (k1 >= 0.0 ? disc : -disc));
        va = r / k2;
        vb = r != 0.0 ? k0 / r : va;
    }
    vec2 best = vec2(0.0, 0.0);
    float bestOff = 1e30;
    for (int i = 0; i < 2; ++i) {
        float v = i == 0 ? va : vb;
        vec2 den = e2 + g2 * v;
        float u = abs(den.x) >= abs(den.y) ? (h2.x - f2.x * v) / den.x : (h2.y - f2.y * v) / den.y;
        float offset = max(abs(u - 0.5), abs(v - 0.5));
        if (offset < bestOff) { best = vec2(u, v); bestOff = offset; }
    }
    return best;
}

// The light-texture chain (`envbake light-texture`) fetched where the clamped cosine sees the
// mapped quad L: at the point of its plane nearest the origin, at the level of that distance.
vec3 envbakeTexturedFetch(sampler2D lightTexture, vec3 L[4])
{
    vec3 n = cross(L[2] - L[0], L[3] - L[1]);
    float nn = dot(n, n);
    if (!(nn > 0.0)) return vec3(0.0, 0.0, 0.0);
    float dist = dot(n, L[0]);
    vec2 uv = envbakeBilinearCoordinates(L, (dist / nn) * n);
    vec2 size = vec2(textureSize(lightTexture, 0));
    float s = sqrt(size.x * size.y) * abs(dist) / sqrt(nn) / sqrt(0.5 * sqrt(nn));
    float lod = s < 2.0 ? 0.5 * s : log2(s);
    vec4 t = textureLod(lightTexture, clamp(uv, 0.0, 1.0), lod);
    return t.rgb / max(t.a, 1e-30);
}

// Lambert (E / pi) of a unit-radiance disk or ellipse: centre, semi-axes axisU, axisV.
float envbakeDiskIrradiance(vec3 N, vec3 P, vec3 centre, vec3 axisU, vec3 axisV)
{
    vec3 r0, r1, r2;
    envbakeNormalRows(N, r0, r1, r2);
    return envbakeEllipseIn(r0, r1, r2, P, centre, axisU, axisV);
}

vec3 envbakeLtcDiskSpecular(sampler2D ltc1, sampler2D ltc2, vec3 N, vec3 V, vec3 P, float roughness,
                            vec3 f0, float f90, vec3 centre, vec3 axisU, vec3 axisV)
{
    vec3 r0, r1, r2;
    envbakeLtcRows(ltc1, N, V, roughness, r0, r1, r2);
    return envbakeEllipseIn(r0, r1, r2, P, centre, axisU, axisV) * envbakeLtcFresnel(ltc2, N, V, roughness, f0, f90);
}

float envbakeSphereIrradiance(vec3 N, vec3 P, vec3 centre, float radius)
{
    vec3 r0, r1, r2;
    envbakeNormalRows(N, r0, r1, r2);
    return envbakeSphereIn(r0, r1, r2, P, centre, radius);
}

vec3 envbakeLtcSphereSpecular(sampler2D ltc1, sampler2D ltc2, vec3 N, vec3 V, vec3 P, float roughness,
                              vec3 f0, float f90, vec3 centre, float radius)
{
    vec3 r0, r1, r2;
    envbakeLtcRows(ltc1, N, V, roughness, r0, r1, r2);
    return envbakeSphereIn(r0, r1, r2, P, centre, radius) * envbakeLtcFresnel(ltc2, N, V, roughness, f0, f90);
}

float envbakeLineIrradiance(vec3 N, vec3 P, vec3 p0, vec3 p1, float radius)
{
    vec3 r0, r1, r2;
    envbakeNormalRows(N, r0, r1, r2);
    return envbakeTubeIn(r0, r1, r2, false, P, p0, p1, radius);
}

vec3 envbakeLtcLineSpecular(sampler2D ltc1, sampler2D ltc2, vec3 N, vec3 V, vec3 P, float roughness,
                            vec3 f0, float f90, vec3 p0, vec3 p1, float radius)
{
    vec3 r0, r1, r2;
    envbakeLtcRows(ltc1, N, V, roughness, r0, r1, r2);
    return envbakeTubeIn(r0, r1, r2, true, P, p0, p1, radius) * envbakeLtcFresnel(ltc2, N, V, roughness, f0, f90);
}

// Lambert (E / pi, RGB) of a quad whose radiance is its texture: (0, 0) at quad[0], u along
// quad[0] -> quad[1], v along quad[0] -> quad[3]; lightTexture: the chain, trilinear, clamp.
vec3 envbakeTexturedIrradiance(sampler2D lightTexture, vec3 N, vec3 P, vec3 quad[4])
{
    vec3 r0, r1, r2;
    envbakeNormalRows(N, r0, r1, r2);
    vec3 L[4];
    for (int i = 0; i < 4; ++i) L[i] = envbakeMap(r0, r1, r2, quad[i] - P);
    return envbakeClippedFormFactor(L) * envbakeTexturedFetch(lightTexture, L);
}

vec3 envbakeLtcTexturedSpecular(sampler2D ltc1, sampler2D ltc2, sampler2D lightTexture, vec3 N, vec3 V,
                                vec3 P, float roughness, vec3 f0, float f90, vec3 quad[4])
{
    vec3 r0, r1, r2;
    envbakeLtcRows(ltc1, N, V, roughness, r0, r1, r2);
    vec3 L[4];
    for (int i = 0; i < 4; ++i) L[i] = envbakeMap(r0, r1, r2, quad[i] - P);
    return envbakeClippedFormFactor(L) * envbakeTexturedFetch(lightTexture, L)
         * envbakeLtcFresnel(ltc2, N, V, roughness, f0, f90);
}
"""

_HLSL_WORDS = (
    ("sampler2D ltc1, sampler2D ltc2, sampler2D lightTexture",
     "Texture2D ltc1, Texture2D ltc2, SamplerState ltcSampler, Texture2D lightTexture, SamplerState lightSampler"),
    ("sampler2D ltc1, sampler2D ltc2", "Texture2D ltc1, Texture2D ltc2, SamplerState ltcSampler"),
    ("sampler2D ltc1,", "Texture2D ltc1, SamplerState ltcSampler,"),
    ("sampler2D ltc2,", "Texture2D ltc2, SamplerState ltcSampler,"),
    ("sampler2D lightTexture", "Texture2D lightTexture, SamplerState lightSampler"),
    ("envbakeLtcRows(ltc1,", "envbakeLtcRows(ltc1, ltcSampler,"),
    ("envbakeLtcFresnel(ltc2,", "envbakeLtcFresnel(ltc2, ltcSampler,"),
    ("envbakeTexturedFetch(lightTexture,", "envbakeTexturedFetch(lightTexture, lightSampler,"),
    ("texture(ltc1, uv)", "ltc1.SampleLevel(ltcSampler, uv, 0.0)"),
    ("texture(ltc2, uv)", "ltc2.SampleLevel(ltcSampler, uv, 0.0)"),
    ("textureLod(lightTexture, clamp(uv, 0.0, 1.0), lod)",
     "lightTexture.SampleLevel(lightSampler, clamp(uv, 0.0, 1.0), lod)"),
    ("vec2 size = vec2(textureSize(lightTexture, 0));",
     "uint width, height, levels; lightTexture.GetDimensions(0, width, height, levels); "
     "float2 size = float2(width, height);"),
    ("? 0.0 : atan(y, x);", "? 0.0 : atan2(y, x);"),
    ("vec2", "float2"), ("vec3", "float3"), ("vec4", "float4"))


def shape_functions(language="glsl"):
    """The source of the functions above in GLSL (4.x / ES 3) or HLSL."""
    src = (_SHAPES_GLSL.replace("INV_TWO_PI", repr(1.0 / (2.0 * math.pi)))
           .replace("THIN", repr(THIN)))
    if language != "glsl":
        for a, b in _HLSL_WORDS:
            src = src.replace(a, b)
    return src
