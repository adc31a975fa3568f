"""The runtime probe filter's GPU passes (lighting/fastfilter.py has the method and the CPU
twin), from one source for GLSL ES 3.00 (WebGL2), GLSL 4.50 and HLSL (Shader Model 5).

Every texture is read with integer texel fetches (no filtering, no seamless-cube rules), so a
GPU computes what the CPU twin computes, to float32 rounding. The cube levels are 2D array
textures of 6 layers (face order +X -X +Y -Y +Z -Z, row 0 at t = -1, SPEC.md). The passes,
each a full-screen triangle into one face (layer) of one target:

  1. pyramid   P_(k+1) face f from P_k (P_0: level 0), k = 0 .. 6: quadratic B-spline with
               the neighbouring faces as borders (sphere/bspline.py); the same for the
               residual R_0 -> R_1 .. R_7 (pass 3)
  2. hot       MAP_LUMINANCE 256^2 -> 32^2 -> 4^2 -> 2^2 (sums of 8x8, 8x8, 2x2: REDUCE),
               THRESHOLD (1 texel), MAP_HOT and its two REDUCEs into 2 x 2 cells a face,
               PACK (one RGBA32UI texel a cell), RESIDUAL R_0 = L - phi H
  4. filter    level i face f from the tap table and the pyramid atlas (levels 2 .. 7 of P for
               level 1, of R plus the hot cells for the others): one draw per face and level

The pyramid atlas is one 2D array texture of 64 x 64 x 36 layers (a 256 chain): level k's face
f in layer 6 (k - 2) + f, its n_k x n_k texels from (0, 0); each level is copied there after
pass 1 made it.
"""

COMMON = r"""
// ---------------------------------------------------------------- envbake fast filter: geometry
// n x (unnormalised direction) of texel (column i, row j) of an n-face (SPEC.md's face table at
// sc = 2(i + .5)/n - 1, tc = 2(j + .5)/n - 1): one component is +-n, the other two odd.
ivec3 ebTexelVector(int face, int i, int j, int n)
{
    int s = 2 * i + 1 - n;
    int t = 2 * j + 1 - n;
    if (face == 0) return ivec3(n, -t, -s);
    if (face == 1) return ivec3(-n, -t, s);
    if (face == 2) return ivec3(s, n, t);
    if (face == 3) return ivec3(s, -n, -t);
    if (face == 4) return ivec3(s, -t, n);
    return ivec3(-s, -t, -n);
}

// (face, column, row) of a texel vector of an n-face.
ivec3 ebVectorTexel(ivec3 v, int n)
{
    if (v.x == n) return ivec3(0, (n - 1 - v.z) / 2, (n - 1 - v.y) / 2);
    if (v.x == -n) return ivec3(1, (n - 1 + v.z) / 2, (n - 1 - v.y) / 2);
    if (v.y == n) return ivec3(2, (n - 1 + v.x) / 2, (n - 1 + v.z) / 2);
    if (v.y == -n) return ivec3(3, (n - 1 + v.x) / 2, (n - 1 - v.z) / 2);
    if (v.z == n) return ivec3(4, (n - 1 + v.x) / 2, (n - 1 - v.y) / 2);
    return ivec3(5, (n - 1 - v.x) / 2, (n - 1 - v.y) / 2);
}

// The symmetry of the cube taking texel (face, i, j) into the fundamental 1/48 of the sphere,
// x >= y >= z >= 0 (face +X, column c < n/2, row r <= c): the position c (c + 1)/2 + r, and the
// axes a and signs s with canonical component m = s_m v[a_m] (ties keep axis order).
int ebFold(int face, int i, int j, int n, out ivec3 axes, out ivec3 signs)
{
    ivec3 v = ebTexelVector(face, i, j, n);
    int a0 = abs(v.x) == n ? 0 : (abs(v.y) == n ? 1 : 2);
    int a1 = a0 == 0 ? 1 : 0;
    int a2 = a0 == 2 ? 1 : 2;
    if (abs(v[a2]) > abs(v[a1])) { int t = a1; a1 = a2; a2 = t; }
    axes = ivec3(a0, a1, a2);
    signs = ivec3(v[a0] > 0 ? 1 : -1, v[a1] > 0 ? 1 : -1, v[a2] > 0 ? 1 : -1);
    int col = (n - 1 - abs(v[a2])) / 2;
    int row = (n - 1 - abs(v[a1])) / 2;
    return col * (col + 1) / 2 + row;
}

// The texel vector whose canonical vector is u under the fold (axes, signs).
ivec3 ebUnfold(ivec3 u, ivec3 axes, ivec3 signs)
{
    ivec3 v = ivec3(0, 0, 0);
    v[axes.x] = signs.x * u.x;
    v[axes.y] = signs.y * u.y;
    v[axes.z] = signs.z * u.z;
    return v;
}

vec3 ebFaceDirection(int face, float s, float t)
{
    if (face == 0) return vec3(1.0, -t, -s);
    if (face == 1) return vec3(-1.0, -t, s);
    if (face == 2) return vec3(s, 1.0, t);
    if (face == 3) return vec3(s, -1.0, -t);
    if (face == 4) return vec3(s, -t, 1.0);
    return vec3(-s, -t, -1.0);
}

// (face, sc, tc) of a direction: the face of its major axis (ties go to x, then y).
int ebDirectionFace(vec3 d, out float s, out float t)
{
    vec3 a = abs(d);
    if (a.x >= a.y && a.x >= a.z) {
        s = (d.x >= 0.0 ? -d.z : d.z) / a.x;
        t = -d.y / a.x;
        return d.x >= 0.0 ? 0 : 1;
    }
    if (a.y >= a.z) {
        s = d.x / a.y;
        t = (d.y >= 0.0 ? d.z : -d.z) / a.y;
        return d.y >= 0.0 ? 2 : 3;
    }
    s = (d.z >= 0.0 ? d.x : -d.x) / a.z;
    t = -d.y / a.z;
    return d.z >= 0.0 ? 4 : 5;
}

// The solid angle of the face square [x0, x0 + h] x [y0, y0 + h]: 3 x 3 Gauss-Legendre of
// (1 + s^2 + t^2)^(-3/2), as bspline.texel_solid_angle.
float ebGaussNode(int a) { return a == 0 ? 0.1127016653792583 : (a == 1 ? 0.5 : 0.8872983346207417); }
float ebGaussWeight(int a) { return a == 1 ? 0.4444444444444444 : 0.2777777777777778; }
float ebTexelSolidAngle(float x0, float y0, float h)
{
    float total = 0.0;
    for (int b = 0; b < 3; ++b) {
        float t = y0 + ebGaussNode(b) * h;
        for (int a = 0; a < 3; ++a) {
            float s = x0 + ebGaussNode(a) * h;
            float q = 1.0 + s * s + t * t;
            total += ebGaussWeight(a) * ebGaussWeight(b) / (q * sqrt(q));
        }
    }
    return total * h * h;
}
"""

PYRAMID = r"""
// ---------------------------------------------------------------- pass 1: the B-spline pyramid
// Texel (i, j) of a padded face, i, j in -1 .. n: inside, the texel; on an edge, the bilinear
// lookup of the face its centre's direction falls on; at a corner, the two other faces' texels
// at that cube corner, 1/2 each (sphere/bspline.py's border_taps).
vec3 ebPadded(int face, int i, int j, int n)
{
    bool inI = i >= 0 && i < n;
    bool inJ = j >= 0 && j < n;
    if (inI && inJ) return EB_LOAD_SOURCE(i, j, face);
    if (!inI && !inJ) {
        ivec3 v = ebTexelVector(face, clamp(i, 0, n - 1), clamp(j, 0, n - 1), n);
        ivec3 c = ivec3(v.x > 0 ? 1 : -1, v.y > 0 ? 1 : -1, v.z > 0 ? 1 : -1);
        vec3 sum = vec3(0.0, 0.0, 0.0);
        for (int a = 0; a < 3; ++a) {
            if (abs(v[a]) == n) continue;
            ivec3 w = c * (n - 1);
            w[a] = c[a] * n;
            ivec3 q = ebVectorTexel(w, n);
            sum += 0.5 * EB_LOAD_SOURCE(q.y, q.z, q.x);
        }
        return sum;
    }
    float h = 2.0 / float(n);
    vec3 d = ebFaceDirection(face, (float(i) + 0.5) * h - 1.0, (float(j) + 0.5) * h - 1.0);
    float s;
    float t;
    int f = ebDirectionFace(d, s, t);
    float fx = clamp((s + 1.0) * 0.5 * float(n) - 0.5, 0.0, float(n - 1));
    float fy = clamp((t + 1.0) * 0.5 * float(n) - 0.5, 0.0, float(n - 1));
    int x0 = min(int(fx), max(n - 2, 0));
    int y0 = min(int(fy), max(n - 2, 0));
    int x1 = min(x0 + 1, n - 1);
    int y1 = min(y0 + 1, n - 1);
    float ax = fx - float(x0);
    float ay = fy - float(y0);
    return (EB_LOAD_SOURCE(x0, y0, f) * (1.0 - ax) + EB_LOAD_SOURCE(x1, y0, f) * ax) * (1.0 - ay)
         + (EB_LOAD_SOURCE(x0, y1, f) * (1.0 - ax) + EB_LOAD_SOURCE(x1, y1, f) * ax) * ay;
}

float ebMask(int a) { return (a == 0 || a == 3) ? 0.125 : 0.375; }

// Texel (i, j) of face `face` of the level below an n-face one: sum m_a m_b omega_ab P over
// the padded 4 x 4 texels 2i-1 .. 2i+2, 2j-1 .. 2j+2, over sum m_a m_b omega_ab.
vec3 ebPyramidTexel(int face, int i, int j, int n)
{
    float h = 2.0 / float(n);
    vec3 sum = vec3(0.0, 0.0, 0.0);
    float total = 0.0;
    for (int b = 0; b < 4; ++b) {
        for (int a = 0; a < 4; ++a) {
            int ii = 2 * i - 1 + a;
            int jj = 2 * j - 1 + b;
            float w = ebMask(a) * ebMask(b) * ebTexelSolidAngle(float(ii) * h - 1.0, float(jj) * h - 1.0, h);
            sum += w * ebPadded(face, ii, jj, n);
            total += w;
        }
    }
    return sum / total;
}
"""

HOT = r"""
// ---------------------------------------------------------------- pass 2: the hot cells
// Reduction: the sum of a block x block square of the source's two targets, or (map modes)
// of level 0's texels mapped to (omega L, omega Y) / (omega H, omega Y_H) and (omega Y_H d, 0).
void ebReduce(int face, int i, int j, int block, int mode, int n, float threshold, vec3 luminance,
              out vec4 first, out vec4 second)
{
    first = vec4(0.0, 0.0, 0.0, 0.0);
    second = vec4(0.0, 0.0, 0.0, 0.0);
    float h = 2.0 / float(n);
    for (int b = 0; b < block; ++b) {
        for (int a = 0; a < block; ++a) {
            int x = i * block + a;
            int y = j * block + b;
            if (mode == 0) {
                first += EB_LOAD_REDUCE_A(x, y, face);
                second += EB_LOAD_REDUCE_B(x, y, face);
                continue;
            }
            vec3 L = EB_LOAD_SOURCE(x, y, face);
            float omega = ebTexelSolidAngle(float(x) * h - 1.0, float(y) * h - 1.0, h);
            float Y = dot(L, luminance);
            if (mode == 1) {
                first += vec4(omega * L, omega * Y);
                continue;
            }
            float excess = Y > threshold ? 1.0 - threshold / Y : 0.0;
            vec3 hot = L * excess;
            float hotY = omega * dot(hot, luminance);
            vec3 v = vec3(ebTexelVector(face, x, y, n));
            first += vec4(omega * hot, hotY);
            second += vec4(normalize(v) * hotY, 0.0);
        }
    }
}

// phi of a cell from its sums: 1 below spread.x (radians), 0 above spread.y.
float ebCellPhi(vec4 first, vec4 second, vec2 spread, out float spread2)
{
    float len = length(second.xyz);
    spread2 = 0.0;
    if (!(first.w > 0.0) || !(len > 0.0)) return 0.0;
    spread2 = max(2.0 * (1.0 - len / first.w), 0.0);
    return clamp((spread.y - sqrt(spread2)) / (spread.y - spread.x), 0.0, 1.0);
}

// A cell's (energy, Y energy) and (Y-weighted direction sum) -> its packed record:
// (float bits of s = max energy, half(E.r / s, E.g / s), half(E.b / s, spread^2), octahedral d
// as two 16-bit unorms), with phi (0 .. 1 across spread, radians) folded into the energy.
uvec4 ebPackCell(vec4 first, vec4 second, vec2 spread)
{
    float spread2;
    float phi = ebCellPhi(first, second, spread, spread2);
    vec3 e = first.xyz * phi;
    vec3 d = normalize(second.xyz);
    float s = max(e.x, max(e.y, e.z));
    if (!(s > 0.0)) return uvec4(0u, 0u, 0u, 0u);
    vec2 o = d.xy / (abs(d.x) + abs(d.y) + abs(d.z));
    if (d.z < 0.0) o = vec2((1.0 - abs(o.y)) * (o.x >= 0.0 ? 1.0 : -1.0), (1.0 - abs(o.x)) * (o.y >= 0.0 ? 1.0 : -1.0));
    uvec2 q = uvec2(clamp(o * 0.5 + 0.5, 0.0, 1.0) * 65535.0 + 0.5);
    return uvec4(ebFloatBits(s), ebPackHalf2(e.x / s, e.y / s), ebPackHalf2(e.z / s, spread2), q.x | (q.y << 16));
}

vec3 ebCellEnergy(uvec4 c)
{
    float s = ebAsFloat(c.x);
    return s * vec3(ebHalfLow(c.y), ebHalfHigh(c.y), ebHalfLow(c.z));
}

vec3 ebCellDirection(uvec4 c)
{
    vec2 o = vec2(float(c.w & 65535u), float(c.w >> 16)) / 65535.0 * 2.0 - 1.0;
    vec3 d = vec3(o.x, o.y, 1.0 - abs(o.x) - abs(o.y));
    if (d.z < 0.0) d.xy = vec2((1.0 - abs(o.y)) * (o.x >= 0.0 ? 1.0 : -1.0), (1.0 - abs(o.x)) * (o.y >= 0.0 ? 1.0 : -1.0));
    return normalize(d);
}

// Texel (i, j) of face `face` of the residual R_0 = L - phi H (phi of its hot cell).
vec3 ebResidualTexel(int face, int i, int j)
{
    vec3 L = EB_LOAD_SOURCE(i, j, face);
    float threshold = EB_LOAD_THRESHOLD();
    int m = ebSourceSize / ebCells;
    float spread2;
    float phi = ebCellPhi(EB_LOAD_REDUCE_A(i / m, j / m, face), EB_LOAD_REDUCE_B(i / m, j / m, face),
                          ebSpread, spread2);
    float Y = dot(L, ebLuminance);
    float excess = Y > threshold ? 1.0 - threshold / Y : 0.0;
    return L - phi * excess * L;
}

// GGX's D(h)(r.l)+ / norm at mu = r.d with the spread's second-order term s^2/4 Lap K.
float ebHotKernel(float mu, float alpha, float spread2, float norm)
{
    if (mu <= 0.0) return 0.0;
    float a2 = alpha * alpha;
    float gp = 0.5 * (a2 - 1.0);
    float g = 1.0 + gp * (1.0 + mu);
    float d = a2 / (3.141592653589793 * g * g);
    float d1 = -2.0 * gp * d / g;
    float d2 = 6.0 * gp * gp * d / (g * g);
    float k1 = d + mu * d1;
    float k2 = 2.0 * d1 + mu * d2;
    return max(mu * d + 0.25 * spread2 * ((1.0 - mu * mu) * k2 - 2.0 * mu * k1), 0.0) / norm;
}
"""

FILTER = r"""
// ---------------------------------------------------------------- pass 4: the taps
// Texel (i, j) of face `face` of a level of face n: the weighted sum of its taps into the
// pyramid atlas, each tap a 32-bit word (address << 16 | half weight), four to a table texel,
// row `tableRow` + the texel's position; then the hot cells (count 0 for level 1).
vec3 ebFilterTexel(int face, int i, int j, int n, int size, int tableRow, int taps, int hotCount,
                   float alpha, float norm)
{
    ivec3 axes;
    ivec3 signs;
    int position = ebFold(face, i, j, n, axes, signs);
    vec3 sum = vec3(0.0, 0.0, 0.0);
    for (int t = 0; t < taps; t += 4) {
        uvec4 words = EB_LOAD_TAPS(t / 4, tableRow + position);
        for (int c = 0; c < 4; ++c) {
            uint word = words[c];
            float w = ebHalfLow(word);
            if (w == 0.0) continue;
            int address = int(word >> 16);
            int k = 2;
            int start = 0;
            int nk = size >> 2;
            for (int m = 2; m < 7; ++m) {
                int next = start + 6 * nk * nk;
                if (address < next) break;
                start = next;
                k += 1;
                nk = nk >> 1;
            }
            int local = address - start;
            int f = local / (nk * nk);
            int rest = local - f * nk * nk;
            ivec3 u = ebTexelVector(f, rest - (rest / nk) * nk, rest / nk, nk);
            ivec3 q = ebVectorTexel(ebUnfold(u, axes, signs), nk);
            sum += w * EB_LOAD_ATLAS(q.y, q.z, 6 * (k - 2) + q.x);
        }
    }
    if (hotCount > 0) {
        vec3 r = normalize(vec3(ebTexelVector(face, i, j, n)));
        for (int c = 0; c < hotCount; ++c) {
            uvec4 cell = EB_LOAD_HOT(c);
            if (cell.x == 0u) continue;
            sum += ebHotKernel(dot(r, ebCellDirection(cell)), alpha, ebHalfHigh(cell.z), norm) * ebCellEnergy(cell);
        }
    }
    return sum;
}
"""

# The passes' entry points, in GLSL (ES 3.00 / 4.50) and HLSL, each selected by its name.
GLSL_MAIN = {
    "pyramid": """
EB_OUT vec4 ebColor;
void main() { ivec2 p = ivec2(gl_FragCoord.xy); ebColor = vec4(ebPyramidTexel(ebFace, p.x, p.y, ebSourceSize), 1.0); }
""",
    "reduce": """
EB_OUT0 vec4 ebFirst;
EB_OUT1 vec4 ebSecond;
void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    float threshold = ebMode == 2 ? EB_LOAD_THRESHOLD() : 0.0;
    ebReduce(ebFace, p.x, p.y, ebBlock, ebMode, ebSourceSize, threshold, ebLuminance, ebFirst, ebSecond);
}
""",
    "threshold": """
EB_OUT vec4 ebColor;
void main()
{
    float total = 0.0;
    for (int f = 0; f < 6; ++f)
        for (int j = 0; j < ebCells; ++j)
            for (int i = 0; i < ebCells; ++i) total += EB_LOAD_REDUCE_A(i, j, f).w;
    ebColor = vec4(ebHotRatio * total / (4.0 * 3.141592653589793), 0.0, 0.0, 1.0);
}
""",
    "pack": """
EB_OUTU uvec4 ebCell;
void main()
{
    int c = int(gl_FragCoord.x);
    int f = c / (ebCells * ebCells);
    int i = c - f * ebCells * ebCells;
    ebCell = ebPackCell(EB_LOAD_REDUCE_A(i - (i / ebCells) * ebCells, i / ebCells, f),
                        EB_LOAD_REDUCE_B(i - (i / ebCells) * ebCells, i / ebCells, f), ebSpread);
}
""",
    "residual": """
EB_OUT vec4 ebColor;
void main() { ivec2 p = ivec2(gl_FragCoord.xy); ebColor = vec4(ebResidualTexel(ebFace, p.x, p.y), 1.0); }
""",
    "filter": """
EB_OUT vec4 ebColor;
void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    ebColor = vec4(ebFilterTexel(ebFace, p.x, p.y, ebLevelSize, ebSize, ebTableRow, ebTapCount,
                                 ebHotCount, ebAlpha, ebNorm), 1.0);
}
""",
}

GLSL_PRELUDE = """
uniform highp sampler2DArray ebSource;      // level 0, or P_k for the pyramid (6 layers)
uniform highp sampler2DArray ebReduceA;     // a reduction's targets
uniform highp sampler2DArray ebReduceB;
uniform highp sampler2D ebThresholdTexel;   // T in .x
uniform highp sampler2DArray ebAtlas;       // pyramid levels 2 .. 7: layer 6 (k - 2) + face
uniform highp usampler2D ebTaps;            // the tap table
uniform highp usampler2D ebHot;             // the packed hot cells (a row)
uniform vec3 ebLuminance;
uniform float ebHotRatio;
uniform vec2 ebSpread;
uniform float ebAlpha;
uniform float ebNorm;
uniform int ebFace;
uniform int ebSourceSize;
uniform int ebBlock;
uniform int ebMode;                         // reduce: 0 sum, 1 map luminance, 2 map hot
uniform int ebCells;
uniform int ebSize;
uniform int ebLevelSize;
uniform int ebTableRow;
uniform int ebTapCount;
uniform int ebHotCount;
#define EB_LOAD_SOURCE(i, j, f) texelFetch(ebSource, ivec3(i, j, f), 0).rgb
#define EB_LOAD_REDUCE_A(i, j, f) texelFetch(ebReduceA, ivec3(i, j, f), 0)
#define EB_LOAD_REDUCE_B(i, j, f) texelFetch(ebReduceB, ivec3(i, j, f), 0)
#define EB_LOAD_ATLAS(i, j, f) texelFetch(ebAtlas, ivec3(i, j, f), 0).rgb
#define EB_LOAD_TAPS(i, j) texelFetch(ebTaps, ivec2(i, j), 0)
#define EB_LOAD_HOT(c) texelFetch(ebHot, ivec2(c, 0), 0)
#define EB_LOAD_THRESHOLD() texelFetch(ebThresholdTexel, ivec2(0, 0), 0).x
float ebHalfLow(uint bits) { return unpackHalf2x16(bits).x; }
float ebHalfHigh(uint bits) { return unpackHalf2x16(bits).y; }
uint ebPackHalf2(float a, float b) { return packHalf2x16(vec2(a, b)); }
float ebAsFloat(uint bits) { return uintBitsToFloat(bits); }
uint ebFloatBits(float x) { return floatBitsToUint(x); }
"""

HLSL_PRELUDE = """
#define vec2 float2
#define vec3 float3
#define vec4 float4
#define ivec2 int2
#define ivec3 int3
#define ivec4 int4
#define uvec2 uint2
#define uvec4 uint4
#define EB_LOAD_SOURCE(i, j, f) ebSource.Load(int4(i, j, f, 0)).rgb
#define EB_LOAD_REDUCE_A(i, j, f) ebReduceA.Load(int4(i, j, f, 0))
#define EB_LOAD_REDUCE_B(i, j, f) ebReduceB.Load(int4(i, j, f, 0))
#define EB_LOAD_ATLAS(i, j, f) ebAtlas.Load(int4(i, j, f, 0)).rgb
#define EB_LOAD_TAPS(i, j) ebTaps.Load(int3(i, j, 0))
#define EB_LOAD_HOT(c) ebHot.Load(int3(c, 0, 0))
#define EB_LOAD_THRESHOLD() ebThresholdTexel.Load(int3(0, 0, 0)).x
float ebHalfLow(uint bits) { return f16tof32(bits & 65535u); }
float ebHalfHigh(uint bits) { return f16tof32(bits >> 16); }
uint ebPackHalf2(float a, float b) { return f32tof16(a) | (f32tof16(b) << 16); }
float ebAsFloat(uint bits) { return asfloat(bits); }
uint ebFloatBits(float x) { return asuint(x); }
Texture2DArray<float4> ebSource : register(t0);
Texture2DArray<float4> ebReduceA : register(t1);
Texture2DArray<float4> ebReduceB : register(t2);
Texture2D<float4> ebThresholdTexel : register(t3);
Texture2DArray<float4> ebAtlas : register(t4);
Texture2D<uint4> ebTaps : register(t5);
Texture2D<uint4> ebHot : register(t6);
cbuffer EnvbakeFastFilter : register(b0)
{
    float3 ebLuminance;   float ebHotRatio;
    float2 ebSpread;      float ebAlpha;      float ebNorm;
    int ebFace;           int ebSourceSize;   int ebBlock;     int ebMode;
    int ebCells;          int ebSize;         int ebLevelSize; int ebTableRow;
    int ebTapCount;       int ebHotCount;     int ebPad0;      int ebPad1;
};
"""

HLSL_MAIN = {
    "pyramid": """
float4 envbakeFastPyramid(float4 position : SV_Position) : SV_Target
{
    int2 p = int2(position.xy);
    return float4(ebPyramidTexel(ebFace, p.x, p.y, ebSourceSize), 1.0);
}
""",
    "reduce": """
struct EnvbakeReduceOut { float4 first : SV_Target0; float4 second : SV_Target1; };
EnvbakeReduceOut envbakeFastReduce(float4 position : SV_Position)
{
    int2 p = int2(position.xy);
    float threshold = ebMode == 2 ? EB_LOAD_THRESHOLD() : 0.0;
    EnvbakeReduceOut o;
    ebReduce(ebFace, p.x, p.y, ebBlock, ebMode, ebSourceSize, threshold, ebLuminance, o.first, o.second);
    return o;
}
""",
    "threshold": """
float4 envbakeFastThreshold(float4 position : SV_Position) : SV_Target
{
    float total = 0.0;
    for (int f = 0; f < 6; ++f)
        for (int j = 0; j < ebCells; ++j)
            for (int i = 0; i < ebCells; ++i) total += EB_LOAD_REDUCE_A(i, j, f).w;
    return float4(ebHotRatio * total / (4.0 * 3.141592653589793), 0.0, 0.0, 1.0);
}
""",
    "pack": """
uint4 envbakeFastPack(float4 position : SV_Position) : SV_Target
{
    int c = int(position.x);
    int f = c / (ebCells * ebCells);
    int i = c - f * ebCells * ebCells;
    return ebPackCell(EB_LOAD_REDUCE_A(i - (i / ebCells) * ebCells, i / ebCells, f),
                      EB_LOAD_REDUCE_B(i - (i / ebCells) * ebCells, i / ebCells, f), ebSpread);
}
""",
    "residual": """
float4 envbakeFastResidual(float4 position : SV_Position) : SV_Target
{
    int2 p = int2(position.xy);
    return float4(ebResidualTexel(ebFace, p.x, p.y), 1.0);
}
""",
    "filter": """
float4 envbakeFastFilter(float4 position : SV_Position) : SV_Target
{
    int2 p = int2(position.xy);
    return float4(ebFilterTexel(ebFace, p.x, p.y, ebLevelSize, ebSize, ebTableRow, ebTapCount,
                                ebHotCount, ebAlpha, ebNorm), 1.0);
}
""",
}

PASSES = tuple(GLSL_MAIN)
HLSL_ENTRY = {"pyramid": "envbakeFastPyramid", "reduce": "envbakeFastReduce",
              "threshold": "envbakeFastThreshold", "pack": "envbakeFastPack",
              "residual": "envbakeFastResidual", "filter": "envbakeFastFilter"}
BODY = COMMON + PYRAMID + HOT + FILTER


def pass_source(name, language="glsl"):
    """The complete fragment (pixel) shader of pass `name`: 'glsl' (GLSL ES 3.00, WebGL2),
    'glsl450' (GLSL 4.50) or 'hlsl' (Shader Model 5, entry point HLSL_ENTRY[name])."""
    if name not in GLSL_MAIN:
        raise ValueError(f"no pass {name!r}: {', '.join(PASSES)}")
    if language == "hlsl":
        return "// envbake fast filter, pass " + name + " (HLSL, SM 5)\n" + HLSL_PRELUDE + BODY + HLSL_MAIN[name]
    outputs = {"glsl": ("out", "layout(location = 0) out", "layout(location = 1) out", "out"),
               "glsl450": ("layout(location = 0) out", "layout(location = 0) out",
                           "layout(location = 1) out", "layout(location = 0) out")}[language]
    head = ("#version 300 es\nprecision highp float;\nprecision highp int;\n"
            "precision highp sampler2DArray;\nprecision highp usampler2D;\n" if language == "glsl"
            else "#version 450\n")
    prelude = GLSL_PRELUDE if language == "glsl" else GLSL_PRELUDE.replace("highp ", "")
    main = GLSL_MAIN[name]
    for word, value in zip(("EB_OUT0", "EB_OUT1", "EB_OUTU", "EB_OUT"), outputs[1:] + (outputs[0],)):
        main = main.replace(word + " ", value + " ")
    if language == "glsl450":
        main = main.replace("highp ", "")
    return head + "// envbake fast filter, pass " + name + "\n" + prelude + BODY + main


def vertex_source(language="glsl"):
    """The full-screen triangle every pass draws (no vertex buffer: gl_VertexID / SV_VertexID)."""
    if language == "hlsl":
        return ("float4 envbakeFastVertex(uint id : SV_VertexID) : SV_Position\n{\n"
                "    float2 p = float2((id << 1) & 2, id & 2);\n"
                "    return float4(p * 2.0 - 1.0, 0.0, 1.0);\n}\n")
    head = "#version 300 es\n" if language == "glsl" else "#version 450\n"
    return (head + "void main()\n{\n    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));\n"
            "    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);\n}\n")


def hlsl_library():
    """Every pass and the vertex shader in one HLSL file (Shader Model 5), entry points
    HLSL_ENTRY and envbakeFastVertex."""
    return ("// envbake fast filter: every pass (HLSL, SM 5); entry points " + ", ".join(HLSL_ENTRY.values())
            + ", envbakeFastVertex\n" + HLSL_PRELUDE + BODY + "".join(HLSL_MAIN[name] for name in PASSES)
            + vertex_source("hlsl"))
