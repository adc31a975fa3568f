"use strict";
// envbake view: the bake in this page (script#bake) rendered with WebGL2, one full-screen
// triangle, every pixel ray-cast in the fragment shader. Scenes:
//   row     preview's grid: dielectric (F0 0.04, white) and gold rows, roughness 0..1 across,
//           orthographic spheres seen from +Z, the environment behind through a 60 degree pinhole
//   sphere  one sphere with the roughness, metalness and base colour sliders
//   floor   the floor y = 0 lit by an area light (a rectangle, the same textured, a disk, a
//           sphere or a tube): Lambert and the LTC specular (envbake's area-light functions),
//           when the bake has LTC tables
// The spheres read the chain by split sum, dominant direction or the 4-tap table (lookup).
// Tone mapping: ACES filmic (Narkowicz 2015) of radiance x 2^EV, then sRGB, as `preview`.
(function () {
  const bake = JSON.parse(document.getElementById("bake").textContent);
  const canvas = document.getElementById("view");
  const errorBox = document.getElementById("error");
  const viewer = { frames: 0, ready: false, error: null };
  window.envbakeViewer = viewer;

  function fail(message) {
    viewer.error = message;
    errorBox.style.display = "block";
    errorBox.textContent = message;
    console.error("envbake view: " + message);
  }

  document.getElementById("caption").replaceChildren(...bake.caption.map((line) => {
    const div = document.createElement("div");
    div.textContent = line;
    return div;
  }));

  const gl = canvas.getContext("webgl2", { antialias: false, alpha: false, depth: false,
                                           preserveDrawingBuffer: true });
  if (!gl) {
    fail("this page needs WebGL2 (a browser from 2021 on, with hardware or software GL)");
    return;
  }

  // ------------------------------------------------------------------------- data

  function halves(base64) {
    const text = atob(base64);
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
    return new Uint16Array(bytes.buffer, 0, bytes.length >> 1);
  }

  function setFilter(target, minFilter) {
    gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, minFilter);
    gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(target, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(target, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  }

  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
  const levels = bake.chain.sizes.length;
  const cube = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_CUBE_MAP, cube);
  {
    // level by level, faces +X, -X, +Y, -Y, +Z, -Z, rows top first: a GL cube map as uploaded
    const texels = halves(bake.chain.data);
    let offset = 0;
    bake.chain.sizes.forEach((n, level) => {
      if (offset >= texels.length) return;        // --gpu-filter: the page holds level 0 only
      for (let face = 0; face < 6; ++face) {
        gl.texImage2D(gl.TEXTURE_CUBE_MAP_POSITIVE_X + face, level, gl.RGB16F, n, n, 0, gl.RGB,
                      gl.HALF_FLOAT, texels.subarray(offset, offset + 3 * n * n));
        offset += 3 * n * n;
      }
    });
    if (bake.gpuFilter) {
      // envbake fastfilter's passes (EnvbakeFastFilter, above) make levels 1.. from level 0
      const started = performance.now();
      const n0 = bake.chain.sizes[0];
      const level0 = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D_ARRAY, level0);
      gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, gl.RGB16F, n0, n0, 6);
      gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
      gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
      gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, 0, n0, n0, 6, gl.RGB, gl.HALF_FLOAT,
                       texels.subarray(0, 18 * n0 * n0));
      const words = atob(bake.gpuFilter.taps);
      const bytes = new Uint8Array(words.length);
      for (let i = 0; i < words.length; ++i) bytes[i] = words.charCodeAt(i);
      const filter = new EnvbakeFastFilter(gl, { ...bake.gpuFilter, taps: new Uint32Array(bytes.buffer) });
      const filtered = filter.run(level0);
      gl.bindTexture(gl.TEXTURE_CUBE_MAP, cube);
      for (let level = 1; level < levels; ++level) {
        const n = bake.chain.sizes[level];
        const rgba = filter.read(filtered[level], n);
        for (let face = 0; face < 6; ++face) {
          const rgb = new Float32Array(3 * n * n);
          for (let t = 0; t < n * n; ++t)
            for (let c = 0; c < 3; ++c) rgb[3 * t + c] = rgba[4 * (face * n * n + t) + c];
          gl.texImage2D(gl.TEXTURE_CUBE_MAP_POSITIVE_X + face, level, gl.RGB16F, n, n, 0, gl.RGB,
                        gl.FLOAT, rgb);
        }
      }
      viewer.gpuFilterMilliseconds = performance.now() - started;
    }
    gl.texParameteri(gl.TEXTURE_CUBE_MAP, gl.TEXTURE_BASE_LEVEL, 0);
    gl.texParameteri(gl.TEXTURE_CUBE_MAP, gl.TEXTURE_MAX_LEVEL, levels - 1);
    setFilter(gl.TEXTURE_CUBE_MAP, gl.LINEAR_MIPMAP_LINEAR);   // WebGL2 filters cubes seamlessly
  }

  function table(entry, data, channels) {
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, tex);
    const [format, internal] = channels === 2 ? [gl.RG, gl.RG16F] : [gl.RGBA, gl.RGBA16F];
    gl.texImage2D(gl.TEXTURE_2D, 0, internal, entry.size[0], entry.size[1], 0, format,
                  gl.HALF_FLOAT, halves(data));
    setFilter(gl.TEXTURE_2D, gl.LINEAR);
    return tex;
  }
  const lut = table(bake.lut, bake.lut.data, 2);
  const ltc = bake.ltc ? bake.ltc.data.map((data) => table(bake.ltc, data, 4)) : null;
  const taps = bake.taps ? table(bake.taps, bake.taps.data, 4) : null;
  // the textured area light's chain (`envbake light-texture` of preview's test texture)
  const areaLights = bake.areaLights || null;
  let lightTexture = null;
  if (areaLights) {
    lightTexture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, lightTexture);
    const texels = halves(areaLights.texture.data);
    let offset = 0;
    areaLights.texture.sizes.forEach(([w, h], level) => {
      gl.texImage2D(gl.TEXTURE_2D, level, gl.RGBA16F, w, h, 0, gl.RGBA, gl.HALF_FLOAT,
                    texels.subarray(offset, offset + 4 * w * h));
      offset += 4 * w * h;
    });
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAX_LEVEL, areaLights.texture.sizes.length - 1);
    setFilter(gl.TEXTURE_2D, gl.LINEAR_MIPMAP_LINEAR);
  }

  // ------------------------------------------------------------------------- shaders

  const VERTEX = `#version 300 es
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}`;

  const SCENE = `
uniform samplerCube prefiltered;
uniform sampler2D brdfLut;
uniform sampler2D taps;           // envbakeSpecularMultitap's table (K = 4)
uniform int lookup;               // 0 split sum, 1 dominant direction, 2 multi-tap
uniform vec2 resolution;
uniform int mode;                 // 0 row, 1 sphere, 2 floor
uniform int samples;              // per axis, per pixel
uniform mat3 orbit;               // world from view (view: x right, y up, z towards the viewer)
uniform float exposure;           // EV
uniform float background;         // the level shown behind the spheres
uniform float levels;
uniform float tanHalfFov;         // horizontal
uniform float columns[6];
uniform vec3 rowF0[2];
uniform vec3 rowAlbedo[2];
uniform float roughness;
uniform vec3 surfaceF0;
uniform vec3 surfaceAlbedo;
out vec4 fragColour;

vec3 environment(vec2 p)
{
    float dx = (2.0 * p.x / resolution.x - 1.0) * tanHalfFov;
    float dy = -(2.0 * p.y / resolution.x - resolution.y / resolution.x) * tanHalfFov;
    return textureLod(prefiltered, orbit * normalize(vec3(dx, dy, -1.0)), background).rgb;
}

// l: the position on a unit orthographic sphere's disc, seen along -z
vec3 shadeSphere(vec2 l, float r, vec3 f0, vec3 albedo)
{
    vec3 N = orbit * vec3(l, sqrt(max(1.0 - dot(l, l), 0.0)));
    vec3 V = orbit * vec3(0.0, 0.0, 1.0);
    vec3 specular = lookup == 2 ? envbakeSpecularMultitap(prefiltered, brdfLut, taps, N, V, r, f0)
        : lookup == 1 ? envbakeSpecularDominant(prefiltered, brdfLut, levels, N, V, r, f0)
        : envbakeSpecular(prefiltered, brdfLut, levels, N, V, r, f0);
    return albedo * envbakeIrradiance(N) + specular;
}

vec3 rowPixel(vec2 p)
{
    float cell = floor(resolution.x / 6.0);
    int col = min(int(floor(p.x / cell)), 5);
    int row = min(int(floor(p.y / cell)), 1);
    vec2 l = vec2(p.x - (float(col) + 0.5) * cell, -(p.y - (float(row) + 0.5) * cell)) / (0.42 * cell);
    if (dot(l, l) <= 1.0) return shadeSphere(l, columns[col], rowF0[row], rowAlbedo[row]);
    return environment(p);
}

vec3 spherePixel(vec2 p)
{
    vec2 l = vec2(p.x - 0.5 * resolution.x, 0.5 * resolution.y - p.y) / (0.44 * resolution.y);
    if (dot(l, l) <= 1.0) return shadeSphere(l, roughness, surfaceF0, surfaceAlbedo);
    return environment(p);
}

#ifdef ENVBAKE_LTC
uniform sampler2D ltc1;
uniform sampler2D ltc2;
uniform sampler2D lightTexture;   // the textured light's chain
uniform int lightShape;           // 0 quad, 1 textured quad, 2 disk, 3 sphere, 4 tube
uniform vec3 quad[4];             // centre + u + v, centre - u + v, centre - u - v, centre + u - v
                                  // (textured: centre - u + v first, u along +x, v downwards)
uniform vec3 lightCentre;
uniform vec3 lightU;              // half the width along +x (a disk's semi-axis, half a tube)
uniform vec3 lightV;              // half the height, up the tilt
uniform float lightRadius;        // a sphere's or a tube's
uniform float lightRadiance;
uniform vec3 cameraPosition;
uniform vec3 cameraForward;
uniform vec3 cameraRight;
uniform vec3 cameraUp;

// whether the ray o + t d (t > 0) meets the light's emitting surface first, and its relative
// radiance there (a tube's ends are dark)
bool hitsLight(vec3 o, vec3 d, out vec3 radiance)
{
    radiance = vec3(1.0);
    if (lightShape == 3) {
        vec3 f = lightCentre - o;
        float b = dot(f, d);
        return b > 0.0 && b * b - (dot(f, f) - lightRadius * lightRadius) >= 0.0;
    }
    if (lightShape == 4) {
        float halfLength = length(lightU);
        vec3 w = lightU / halfLength;
        vec3 q = o - lightCentre;
        vec3 dp = d - dot(d, w) * w;
        vec3 qp = q - dot(q, w) * w;
        float a = dot(dp, dp), b = 2.0 * dot(dp, qp), c = dot(qp, qp) - lightRadius * lightRadius;
        float disc = b * b - 4.0 * a * c;
        if (a == 0.0 || disc < 0.0 || c < 0.0) return false;
        float t = (-b - sqrt(disc)) / (2.0 * a);
        float s = dot(q, w) + t * dot(d, w);
        return t > 0.0 && abs(s) <= halfLength;
    }
    vec3 normal = cross(lightU, lightV);
    float dn = dot(d, normal);
    if (abs(dn) < 1e-12) return false;
    float t = dot(lightCentre - o, normal) / dn;
    if (t <= 0.0) return false;
    vec3 x = o + t * d - lightCentre;
    float a = dot(x, lightU) / dot(lightU, lightU);
    float b = dot(x, lightV) / dot(lightV, lightV);
    if (lightShape == 2) return a * a + b * b <= 1.0;
    bool inside = abs(a) <= 1.0 && abs(b) <= 1.0;
    if (inside && lightShape == 1) radiance = textureLod(lightTexture, vec2(0.5 + 0.5 * a, 0.5 - 0.5 * b), 0.0).rgb;
    return inside;
}

vec3 floorPixel(vec2 p)
{
    float sx = (2.0 * p.x / resolution.x - 1.0) * tanHalfFov;
    float sy = (1.0 - 2.0 * p.y / resolution.y) * tanHalfFov * resolution.y / resolution.x;
    vec3 d = normalize(cameraForward + sx * cameraRight + sy * cameraUp);
    vec3 seen;
    if (hitsLight(cameraPosition, d, seen)) return lightRadiance * seen;
    if (d.y >= 0.0) return vec3(0.0);
    vec3 P = cameraPosition - (cameraPosition.y / d.y) * d;
    if (abs(P.x) > 4.0 || P.z < -4.0 || P.z > 2.0) return vec3(0.0);
    vec3 N = vec3(0.0, 1.0, 0.0);
    vec3 V = normalize(cameraPosition - P);
    vec3 q[4] = vec3[4](quad[0], quad[1], quad[2], quad[3]);
    vec3 diffuse, specular;
    if (lightShape == 0) {
        diffuse = vec3(envbakePolygonIrradiance(N, P, q));
        specular = envbakeLtcSpecular(ltc1, ltc2, N, V, P, roughness, surfaceF0, 1.0, q);
    } else if (lightShape == 1) {
        diffuse = envbakeTexturedIrradiance(lightTexture, N, P, q);
        specular = envbakeLtcTexturedSpecular(ltc1, ltc2, lightTexture, N, V, P, roughness, surfaceF0, 1.0, q);
    } else if (lightShape == 2) {
        diffuse = vec3(envbakeDiskIrradiance(N, P, lightCentre, lightU, lightV));
        specular = envbakeLtcDiskSpecular(ltc1, ltc2, N, V, P, roughness, surfaceF0, 1.0, lightCentre,
                                          lightU, lightV);
    } else if (lightShape == 3) {
        diffuse = vec3(envbakeSphereIrradiance(N, P, lightCentre, lightRadius));
        specular = envbakeLtcSphereSpecular(ltc1, ltc2, N, V, P, roughness, surfaceF0, 1.0, lightCentre,
                                            lightRadius);
    } else {
        diffuse = vec3(envbakeLineIrradiance(N, P, lightCentre - lightU, lightCentre + lightU, lightRadius));
        specular = envbakeLtcLineSpecular(ltc1, ltc2, N, V, P, roughness, surfaceF0, 1.0,
                                          lightCentre - lightU, lightCentre + lightU, lightRadius);
    }
    return lightRadiance * (surfaceAlbedo * diffuse + specular);
}
#else
vec3 floorPixel(vec2 p) { return vec3(0.0); }
#endif

vec3 tonemap(vec3 linear)
{
    vec3 x = max(linear * exp2(exposure), 0.0);
    vec3 y = clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
    return mix(12.92 * y, 1.055 * pow(y, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), y));
}

void main()
{
    // pixel (x, y) with y down from the top, as preview numbers them
    vec2 pixel = vec2(floor(gl_FragCoord.x), resolution.y - 1.0 - floor(gl_FragCoord.y));
    vec3 sum = vec3(0.0);
    for (int sy = 0; sy < samples; ++sy)
        for (int sx = 0; sx < samples; ++sx) {
            vec2 p = pixel + (vec2(float(sx), float(sy)) + 0.5) / float(samples);
            sum += mode == 0 ? rowPixel(p) : mode == 1 ? spherePixel(p) : floorPixel(p);
        }
    fragColour = vec4(tonemap(sum / float(samples * samples)), 1.0);
}`;

  function compile(type, source) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) {
      fail("shader: " + gl.getShaderInfoLog(shader));
      return null;
    }
    return shader;
  }
  const fragment = "#version 300 es\nprecision highp float;\nprecision highp int;\n" +
    (ltc ? "#define ENVBAKE_LTC 1\n" : "") + bake.shaders + SCENE;
  const vs = compile(gl.VERTEX_SHADER, VERTEX);
  const fs = compile(gl.FRAGMENT_SHADER, fragment);
  if (!vs || !fs) return;
  const program = gl.createProgram();
  gl.attachShader(program, vs);
  gl.attachShader(program, fs);
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) {
    fail("program: " + gl.getProgramInfoLog(program));
    return;
  }
  gl.useProgram(program);
  const uniforms = {};
  for (let i = 0; i < gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS); ++i) {
    const name = gl.getActiveUniform(program, i).name.replace(/\[0\]$/, "");
    uniforms[name] = gl.getUniformLocation(program, name);
  }
  gl.bindVertexArray(gl.createVertexArray());

  // ------------------------------------------------------------------------- state

  const LOOKUPS = ["split-sum", "dominant", "multitap"];
  const DEFAULTS = { mode: "row", lookup: "split-sum", width: null, exposure: 0, roughness: 0.5, metalness: 0,
                     base: "#ffffff", background: 0, yaw: 0, pitch: 0,
                     lightX: 0, lightY: 1.0, lightZ: -3.2, lightW: 2.4, lightH: 0.8, light: "quad" };
  const SHAPES = areaLights ? areaLights.shapes : ["quad"];
  const state = Object.assign({}, DEFAULTS);
  const LIGHT_TILT = (areaLights ? areaLights.tiltDegrees : 35) * Math.PI / 180;   // towards +z
  const LIGHT_RADIANCE = 12.0;
  const FLOOR_ALBEDO = 0.2;
  const CAMERA = [0.0, 1.5, 3.0];
  const TARGET = [0.0, 0.35, -1.5];
  const FLOOR_FOV = 60;

  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const normalize = (a) => scale(a, 1 / Math.hypot(a[0], a[1], a[2]));

  // world from view: yaw about +Y after pitch about +X; columns right, up, back
  function orbitMatrix(yaw, pitch) {
    const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
    return [cy, 0, -sy,   sy * sp, cp, cy * sp,   sy * cp, -sp, cy * cp];
  }

  function floorCamera() {
    const m = orbitMatrix(state.yaw, state.pitch);
    const o = sub(CAMERA, TARGET);
    const turned = [m[0] * o[0] + m[3] * o[1] + m[6] * o[2],
                    m[1] * o[0] + m[4] * o[1] + m[7] * o[2],
                    m[2] * o[0] + m[5] * o[1] + m[8] * o[2]];
    const position = add(TARGET, [turned[0], Math.max(turned[1], 0.05 - TARGET[1]), turned[2]]);
    const forward = normalize(sub(TARGET, position));
    const right = normalize(cross(forward, [0, 1, 0]));
    return { position, forward, right, up: cross(right, forward) };
  }

  // the light's frame, as preview --area-light's SceneLight builds it
  function light() {
    const centre = [state.lightX, state.lightY, state.lightZ];
    const u = [state.lightW / 2, 0, 0];
    const v = scale([0, Math.cos(LIGHT_TILT), Math.sin(LIGHT_TILT)], state.lightH / 2);
    const quad = [add(add(centre, u), v), add(sub(centre, u), v), sub(sub(centre, u), v),
                  sub(add(centre, u), v)];
    return { centre, u, v, radius: state.light === "sphere" ? state.lightH / 2 : state.lightH / 16,
             quad: state.light === "textured" ? [quad[1], quad[0], quad[3], quad[2]] : quad };
  }

  function srgbToLinear(hex) {
    return [1, 3, 5].map((i) => {
      const c = parseInt(hex.slice(i, i + 2), 16) / 255;
      return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
    });
  }

  function canvasSize() {
    const available = Math.max(384, Math.min(1536, window.innerWidth - 320 - 36));
    const width = state.width || Math.floor(available / 6) * 6;
    return [width, state.mode === "row" ? 2 * Math.floor(width / 6) : Math.floor(width / 2)];
  }

  // ------------------------------------------------------------------------- drawing

  function draw() {
    const [width, height] = canvasSize();
    if (canvas.width !== width || canvas.height !== height) {
      canvas.width = width;
      canvas.height = height;
    }
    gl.viewport(0, 0, width, height);
    const mode = { row: 0, sphere: 1, floor: 2 }[state.mode];
    const base = srgbToLinear(state.base);
    const metal = state.metalness;
    gl.uniform2f(uniforms.resolution, width, height);
    gl.uniform1i(uniforms.mode, mode);
    gl.uniform1i(uniforms.samples, mode === 2 ? 1 : 2);     // as preview and preview --area-light
    gl.uniformMatrix3fv(uniforms.orbit, false, orbitMatrix(state.yaw, state.pitch));
    gl.uniform1f(uniforms.exposure, state.exposure);
    gl.uniform1f(uniforms.background, state.background);
    gl.uniform1f(uniforms.levels, levels);
    gl.uniform1f(uniforms.tanHalfFov, Math.tan((mode === 2 ? FLOOR_FOV : bake.fovDegrees) * Math.PI / 360));
    gl.uniform1fv(uniforms.columns, bake.columns);
    gl.uniform3fv(uniforms.rowF0, bake.f0.flat());
    gl.uniform3fv(uniforms.rowAlbedo, [1, 1, 1, 0, 0, 0]);
    gl.uniform1f(uniforms.roughness, state.roughness);
    gl.uniform3fv(uniforms.surfaceF0, base.map((c) => 0.04 + (c - 0.04) * metal));
    gl.uniform3fv(uniforms.surfaceAlbedo,
                  base.map((c) => c * (1 - metal) * (mode === 2 ? FLOOR_ALBEDO : 1)));
    gl.uniform1i(uniforms.lookup, LOOKUPS.indexOf(state.lookup));
    if (taps) {
      gl.activeTexture(gl.TEXTURE4);
      gl.bindTexture(gl.TEXTURE_2D, taps);
      gl.uniform1i(uniforms.taps, 4);
    }
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_CUBE_MAP, cube);
    gl.uniform1i(uniforms.prefiltered, 0);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, lut);
    gl.uniform1i(uniforms.brdfLut, 1);
    if (ltc) {
      ltc.forEach((tex, i) => {
        gl.activeTexture(gl.TEXTURE2 + i);
        gl.bindTexture(gl.TEXTURE_2D, tex);
        gl.uniform1i(uniforms["ltc" + (i + 1)], 2 + i);
      });
      const l = light();
      const c = floorCamera();
      gl.uniform3fv(uniforms.quad, l.quad.flat());
      gl.uniform3fv(uniforms.lightCentre, l.centre);
      gl.uniform3fv(uniforms.lightU, l.u);
      gl.uniform3fv(uniforms.lightV, l.v);
      gl.uniform1f(uniforms.lightRadius, l.radius);
      gl.uniform1i(uniforms.lightShape, SHAPES.indexOf(state.light));
      gl.activeTexture(gl.TEXTURE5);
      gl.bindTexture(gl.TEXTURE_2D, lightTexture);
      gl.uniform1i(uniforms.lightTexture, 5);
      gl.uniform1f(uniforms.lightRadiance, LIGHT_RADIANCE);
      gl.uniform3fv(uniforms.cameraPosition, c.position);
      gl.uniform3fv(uniforms.cameraForward, c.forward);
      gl.uniform3fv(uniforms.cameraRight, c.right);
      gl.uniform3fv(uniforms.cameraUp, c.up);
    }
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    const glError = gl.getError();
    if (glError !== gl.NO_ERROR) fail("WebGL error " + glError);
    viewer.frames += 1;
    viewer.ready = true;
  }

  let pending = false;
  function redraw() {
    showState();
    if (!pending) {
      pending = true;
      requestAnimationFrame(() => { pending = false; draw(); });
    }
  }

  // ------------------------------------------------------------------------- controls

  const sliders = ["exposure", "roughness", "metalness", "base", "background",
                   "lightX", "lightZ", "lightY", "lightW", "lightH"];
  const backgroundSlider = document.getElementById("background");
  const lookupSelect = document.getElementById("lookup");
  const shapeSelect = document.getElementById("lightShape");
  shapeSelect.replaceChildren(...SHAPES.map((name) => {
    const option = document.createElement("option");
    option.value = name;
    option.textContent = name === "textured" ? "textured quad" : name;
    return option;
  }));
  shapeSelect.addEventListener("change", () => set({ light: shapeSelect.value }));
  if (!taps) lookupSelect.querySelector("option[value=multitap]").disabled = true;
  lookupSelect.addEventListener("change", () => set({ lookup: lookupSelect.value }));
  backgroundSlider.max = String(levels - 1);
  backgroundSlider.step = "0.1";
  const format = { exposure: (v) => (v >= 0 ? "+" : "") + v.toFixed(1) + " EV",
                   background: (v) => "level " + v.toFixed(1), base: (v) => v };

  function showState() {
    for (const name of sliders) {
      const input = document.getElementById(name);
      if (String(state[name]) !== input.value) input.value = String(state[name]);
      const show = format[name] || ((v) => v.toFixed(2));
      input.parentElement.querySelector("output").textContent = show(state[name]);
    }
    document.querySelectorAll("#modes button").forEach((b) => {
      b.classList.toggle("on", b.dataset.mode === state.mode);
      if (b.dataset.mode === "floor") b.disabled = !ltc;
    });
    document.getElementById("lightControls").style.display = state.mode === "floor" ? "" : "none";
    lookupSelect.value = state.lookup;
    shapeSelect.value = state.light;
    lookupSelect.parentElement.style.display = state.mode === "floor" ? "none" : "";
    document.getElementById("materialControls").style.display = state.mode === "row" ? "none" : "";
    backgroundSlider.parentElement.style.display = state.mode === "floor" ? "none" : "";
    document.getElementById("hint").textContent = {
      row: "The preview's grid: dielectric (F0 0.04, white) above, gold below, roughness 0 .. 1 " +
           "left to right. Drag to turn the view.",
      sphere: "One sphere with the sliders' material. Drag to turn the view.",
      floor: "An area light (" + (state.light === "textured" ? "a textured quad" : state.light) +
             ", radiance " + LIGHT_RADIANCE + ") over a floor, Lambert + LTC specular. Drag to " +
             "move the light, shift-drag to turn the view, wheel to resize, t to change its shape.",
    }[state.mode] + (ltc ? "" : " (This bake has no LTC tables: bake with --ltc for the area light.)");
  }

  function set(values) {
    for (const [key, value] of Object.entries(values)) {
      if (!(key in DEFAULTS)) throw new Error("envbake view: no setting " + key);
      if (key === "mode" && value === "floor" && !ltc) continue;
      if (key === "lookup" && (!LOOKUPS.includes(value) || (value === "multitap" && !taps))) continue;
      if (key === "light") {
        if (!SHAPES.includes(value)) continue;
        if (value !== state.light && areaLights && !("lightW" in values)) {
          [state.lightW, state.lightH] = areaLights.sizes[value];      // the shape's own size
        }
      }
      state[key] = value;
    }
    state.exposure = Math.min(6, Math.max(-6, state.exposure));
    state.roughness = Math.min(1, Math.max(0, state.roughness));
    state.metalness = Math.min(1, Math.max(0, state.metalness));
    state.background = Math.min(levels - 1, Math.max(0, state.background));
    state.pitch = Math.min(1.5, Math.max(-1.5, state.pitch));
    redraw();
  }
  // for scripts and tests: set({...}) and draw now; returns the number of frames drawn
  viewer.set = (values) => { set(values); pending = false; draw(); return viewer.frames; };
  viewer.state = state;

  for (const name of sliders) {
    document.getElementById(name).addEventListener("input", (e) => {
      set({ [name]: name === "base" ? e.target.value : parseFloat(e.target.value) });
    });
  }
  document.querySelectorAll("#modes button").forEach((b) => {
    b.addEventListener("click", () => set({ mode: b.dataset.mode }));
  });

  function pixelOf(event) {
    const rect = canvas.getBoundingClientRect();
    return [(event.clientX - rect.left) * canvas.width / rect.width,
            (event.clientY - rect.top) * canvas.height / rect.height];
  }

  // the floor point under a pixel, or null
  function floorPoint(pixel) {
    const c = floorCamera();
    const t = Math.tan(FLOOR_FOV * Math.PI / 360);
    const sx = (2 * pixel[0] / canvas.width - 1) * t;
    const sy = (1 - 2 * pixel[1] / canvas.height) * t * canvas.height / canvas.width;
    const d = add(c.forward, add(scale(c.right, sx), scale(c.up, sy)));
    if (d[1] >= 0) return null;
    return add(c.position, scale(d, -c.position[1] / d[1]));
  }

  let drag = null;
  canvas.addEventListener("pointerdown", (e) => {
    canvas.setPointerCapture(e.pointerId);
    const moveLight = state.mode === "floor" && !e.shiftKey;
    const at = moveLight ? floorPoint(pixelOf(e)) : null;
    drag = { x: e.clientX, y: e.clientY, yaw: state.yaw, pitch: state.pitch, moveLight,
             offset: at ? [state.lightX - at[0], state.lightZ - at[2]] : null };
    canvas.style.cursor = "grabbing";
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    if (drag.moveLight) {
      const at = floorPoint(pixelOf(e));
      if (at && drag.offset) {
        set({ lightX: Math.min(3, Math.max(-3, at[0] + drag.offset[0])),
              lightZ: Math.min(1.5, Math.max(-4, at[2] + drag.offset[1])) });
      }
    } else {
      set({ yaw: drag.yaw - (e.clientX - drag.x) * 0.01, pitch: drag.pitch - (e.clientY - drag.y) * 0.01 });
    }
  });
  const endDrag = () => { drag = null; canvas.style.cursor = "grab"; };
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);
  canvas.addEventListener("wheel", (e) => {
    if (state.mode !== "floor") return;
    e.preventDefault();
    const f = Math.exp(-e.deltaY * 0.001);
    set({ lightW: Math.min(5, Math.max(0.1, state.lightW * f)),
          lightH: Math.min(3, Math.max(0.1, state.lightH * f)) });
  }, { passive: false });

  const KEYS = [
    ["1 2 3", "spheres / sphere / area light"],
    ["arrows", "turn the view"],
    ["+ -", "exposure by 0.5 EV"],
    ["[ ]", "roughness by 0.05"],
    ["m", "metalness 0 / 1"],
    ["l", "specular lookup: split sum / dominant / multi-tap"],
    ["b B", "background level up / down"],
    ["w a s d", "move the light (area light)"],
    ["t", "area light: quad / textured quad / disk / sphere / tube"],
    ["r", "reset"],
  ];
  document.getElementById("keys").textContent =
    KEYS.map(([k, what]) => k.padEnd(8) + what).join("\n");
  window.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type !== "range") return;
    const step = Math.PI / 24;
    const actions = {
      "1": { mode: "row" }, "2": { mode: "sphere" }, "3": { mode: "floor" },
      "ArrowLeft": { yaw: state.yaw + step }, "ArrowRight": { yaw: state.yaw - step },
      "ArrowUp": { pitch: state.pitch + step }, "ArrowDown": { pitch: state.pitch - step },
      "+": { exposure: state.exposure + 0.5 }, "=": { exposure: state.exposure + 0.5 },
      "-": { exposure: state.exposure - 0.5 },
      "[": { roughness: +(state.roughness - 0.05).toFixed(2) },
      "]": { roughness: +(state.roughness + 0.05).toFixed(2) },
      "m": { metalness: state.metalness < 0.5 ? 1 : 0 },
      "l": { lookup: LOOKUPS[(LOOKUPS.indexOf(state.lookup) + 1) % (taps ? 3 : 2)] },
      "b": { background: Math.min(levels - 1, Math.floor(state.background) + 1) },
      "B": { background: Math.max(0, Math.ceil(state.background) - 1) },
      "w": { lightZ: Math.max(-4, state.lightZ - 0.1) }, "s": { lightZ: Math.min(1.5, state.lightZ + 0.1) },
      "a": { lightX: Math.max(-3, state.lightX - 0.1) }, "d": { lightX: Math.min(3, state.lightX + 0.1) },
      "t": { light: SHAPES[(SHAPES.indexOf(state.light) + 1) % SHAPES.length] },
      "r": Object.assign({}, DEFAULTS, { mode: state.mode, lookup: state.lookup }),
    };
    const change = actions[e.key];
    if (!change) return;
    e.preventDefault();
    set(change);
  });
  window.addEventListener("resize", () => { if (!state.width) redraw(); });

  showState();
  draw();
})();
