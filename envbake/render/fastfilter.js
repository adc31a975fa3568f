// envbake fast filter: the GPU passes of the runtime probe filter in WebGL2
// (envbake/lighting/fastfilter.py is the method and its CPU twin, fastfilter_shaders.py the
// shader source). Needs EXT_color_buffer_float (float render targets).
//
//   const filter = new EnvbakeFastFilter(gl, ENVBAKE_FAST_FILTER);   // the data of `envbake fastfilter --format js`
//   const levels = filter.run(level0);     // level0: a TEXTURE_2D_ARRAY, size x size x 6 (RGBA16F/32F),
//                                          // complete for texelFetch (RGBA32F: NEAREST filters)
//   // levels[i]: TEXTURE_2D_ARRAY (size >> i)^2 x 6, RGBA32F, level i of the chain (levels[0] = level0);
//   // the same textures on every run (every intermediate target is made once, on the first run)
//   const texels = filter.read(levels[2], size >> 2);   // Float32Array, face-major, RGBA
class EnvbakeFastFilter {
  constructor(gl, data) {
    this.gl = gl;
    this.data = data;
    if (!gl.getExtension("EXT_color_buffer_float")) throw new Error("envbake fast filter: EXT_color_buffer_float is missing");
    this.programs = {};
    for (const name of ["pyramid", "reduce", "threshold", "pack", "residual", "filter"]) this.programs[name] = this.program(data.shaders[name]);
    this.framebuffer = gl.createFramebuffer();
    this.vao = gl.createVertexArray();
    const taps = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, taps);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32UI, data.tableWidth, data.tableHeight);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, data.tableWidth, data.tableHeight, gl.RGBA_INTEGER, gl.UNSIGNED_INT, data.taps);
    this.nearest(gl.TEXTURE_2D);
    this.taps = taps;
    this.targets = {};
  }

  // The texture `key`, made by make() on first use.
  target(key, make) {
    if (!(key in this.targets)) this.targets[key] = make();
    return this.targets[key];
  }

  program(fragment) {
    const gl = this.gl;
    const compile = (type, source) => {
      const shader = gl.createShader(type);
      gl.shaderSource(shader, source);
      gl.compileShader(shader);
      if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error("envbake fast filter: " + gl.getShaderInfoLog(shader));
      return shader;
    };
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl.VERTEX_SHADER, this.data.shaders.vertex));
    gl.attachShader(program, compile(gl.FRAGMENT_SHADER, fragment));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error("envbake fast filter: " + gl.getProgramInfoLog(program));
    return program;
  }

  nearest(target) {
    const gl = this.gl;
    gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.texParameteri(target, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(target, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  }

  array(n, layers = 6, format = this.gl.RGBA32F) {
    const gl = this.gl;
    const texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, texture);
    gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, format, n, n, layers);
    this.nearest(gl.TEXTURE_2D_ARRAY);
    return texture;
  }

  plane(width, height, format) {
    const gl = this.gl;
    const texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, texture);
    gl.texStorage2D(gl.TEXTURE_2D, 1, format, width, height);
    this.nearest(gl.TEXTURE_2D);
    return texture;
  }

  // One full-screen draw of `name` into `targets` ([texture, layer or -1 for a 2D texture]),
  // `width` x `height`, with textures {uniform: [target, texture]} and uniforms {name: value}.
  draw(name, targets, width, height, textures, uniforms) {
    const gl = this.gl;
    const program = this.programs[name];
    gl.useProgram(program);
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.framebuffer);
    targets.forEach(([texture, layer], k) => {
      if (layer < 0) gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + k, gl.TEXTURE_2D, texture, 0);
      else gl.framebufferTextureLayer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + k, texture, 0, layer);
    });
    for (let k = targets.length; k < 2; ++k) gl.framebufferTextureLayer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + k, null, 0, 0);
    gl.drawBuffers(targets.map((_, k) => gl.COLOR_ATTACHMENT0 + k));
    const units = ["ebSource", "ebReduceA", "ebReduceB", "ebThresholdTexel", "ebAtlas", "ebTaps", "ebHot"];
    units.forEach((uniform, unit) => {
      const location = gl.getUniformLocation(program, uniform);
      if (location === null) return;
      gl.uniform1i(location, unit);
      gl.activeTexture(gl.TEXTURE0 + unit);
      const bound = textures[uniform];
      const isArray = uniform !== "ebThresholdTexel" && uniform !== "ebTaps" && uniform !== "ebHot";
      gl.bindTexture(isArray ? gl.TEXTURE_2D_ARRAY : gl.TEXTURE_2D, bound || null);
    });
    for (const [uniform, value] of Object.entries(uniforms)) {
      const location = gl.getUniformLocation(program, uniform);
      if (location === null) continue;
      if (Array.isArray(value)) (value.length === 2 ? gl.uniform2fv : gl.uniform3fv).call(gl, location, value);
      else if (Number.isInteger(value) && !uniform.match(/Alpha|Norm|Ratio/)) gl.uniform1i(location, value);
      else gl.uniform1f(location, value);
    }
    gl.viewport(0, 0, width, height);
    gl.bindVertexArray(this.vao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
  }

  // P_1 .. P_7 of a level-0 array texture, then P_2 .. P_7 copied into one atlas.
  pyramid(level0, name) {
    const gl = this.gl;
    const d = this.data;
    const levels = [level0];
    for (let k = 1; k <= 7; ++k) {
      const n = d.size >> k;
      const target = this.target(name + k, () => this.array(n));
      for (let face = 0; face < 6; ++face)
        this.draw("pyramid", [[target, face]], n, n, { ebSource: levels[k - 1] }, { ebSourceSize: n * 2, ebFace: face });
      levels.push(target);
    }
    const atlas = this.target(name + "atlas", () => this.array(d.size >> 2, 36));
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.framebuffer);
    for (let k = 2; k <= 7; ++k) {
      const n = d.size >> k;
      for (let face = 0; face < 6; ++face) {
        gl.framebufferTextureLayer(gl.READ_FRAMEBUFFER, gl.COLOR_ATTACHMENT0, levels[k], 0, face);
        gl.readBuffer(gl.COLOR_ATTACHMENT0);
        gl.bindTexture(gl.TEXTURE_2D_ARRAY, atlas);
        gl.copyTexSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, 6 * (k - 2) + face, 0, 0, n, n);
      }
    }
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    return atlas;
  }

  // Sums of level 0 mapped by `mode` (1 luminance, 2 hot) over cells of size/grid texels a side.
  reduce(level0, mode, threshold) {
    const d = this.data;
    let n = d.size;
    let source = null;
    let block = 0;
    let first = true;
    while (n > d.hotGrid) {
      block = Math.min(8, n / d.hotGrid);
      const m = n / block;
      const a = this.target(`reduce${mode}a${m}`, () => this.array(m));
      const b = this.target(`reduce${mode}b${m}`, () => this.array(m));
      for (let face = 0; face < 6; ++face)
        this.draw("reduce", [[a, face], [b, face]], m, m,
                  first ? { ebSource: level0, ebThresholdTexel: threshold } : { ebReduceA: source[0], ebReduceB: source[1] },
                  { ebBlock: block, ebMode: first ? mode : 0, ebSourceSize: d.size, ebFace: face, ebLuminance: d.luminance });
      source = [a, b];
      first = false;
      n = m;
    }
    return source;
  }

  run(level0) {
    const gl = this.gl;
    const d = this.data;
    const full = this.pyramid(level0, "P");
    const cells = d.hotGrid;
    const luminance = this.reduce(level0, 1, null);
    const threshold = this.target("threshold", () => this.plane(1, 1, gl.RGBA32F));
    this.draw("threshold", [[threshold, -1]], 1, 1, { ebReduceA: luminance[0] }, { ebCells: cells, ebHotRatio: d.hotRatio });
    const hot = this.reduce(level0, 2, threshold);
    const packed = this.target("hot", () => this.plane(6 * cells * cells, 1, gl.RGBA32UI));
    this.draw("pack", [[packed, -1]], 6 * cells * cells, 1, { ebReduceA: hot[0], ebReduceB: hot[1] },
              { ebCells: cells, ebSpread: d.spread });
    const residual = this.target("residual", () => this.array(d.size));
    for (let face = 0; face < 6; ++face)
      this.draw("residual", [[residual, face]], d.size, d.size,
                { ebSource: level0, ebReduceA: hot[0], ebReduceB: hot[1], ebThresholdTexel: threshold },
                { ebSourceSize: d.size, ebCells: cells, ebFace: face, ebSpread: d.spread, ebLuminance: d.luminance });
    const rest = this.pyramid(residual, "R");
    const out = [level0];
    for (let level = 1; level < d.levels; ++level) {
      const n = d.size >> level;
      const target = this.target("level" + level, () => this.array(n));
      const withHot = level >= d.hotFrom;
      for (let face = 0; face < 6; ++face)
        this.draw("filter", [[target, face]], n, n, { ebAtlas: withHot ? rest : full, ebTaps: this.taps, ebHot: packed },
                  { ebSize: d.size, ebLevelSize: n, ebTableRow: d.rows[level], ebTapCount: d.tapCounts[level],
                    ebHotCount: withHot ? 6 * cells * cells : 0, ebAlpha: d.alphas[level], ebNorm: d.norms[level], ebFace: face });
      out.push(target);
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    return out;
  }

  read(texture, n) {
    const gl = this.gl;
    const out = new Float32Array(6 * n * n * 4);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.framebuffer);
    for (let face = 0; face < 6; ++face) {
      gl.framebufferTextureLayer(gl.READ_FRAMEBUFFER, gl.COLOR_ATTACHMENT0, texture, 0, face);
      gl.readBuffer(gl.COLOR_ATTACHMENT0);
      gl.readPixels(0, 0, n, n, gl.RGBA, gl.FLOAT, out.subarray(face * n * n * 4, (face + 1) * n * n * 4));
    }
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    return out;
  }
}
