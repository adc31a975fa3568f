"""The LTC tables as an ES module for three.js: RectAreaLightTexturesLib's layout (two flat
N x N x 4 float arrays, row 0 first = normal incidence) and a function that puts them where
three.js's RectAreaLight shading reads them (UniformsLib.LTC_FLOAT_1/2 and LTC_HALF_1/2, as
RectAreaLightTexturesLib builds them: RGBA, linear, clamp to edge, no flip)."""
import numpy as np

_INSTALL = """
// Replace three.js's built-in tables (call after RectAreaLightUniformsLib.init()):
//   import * as THREE from 'three';
//   import { RectAreaLightUniformsLib } from 'three/addons/lights/RectAreaLightUniformsLib.js';
//   import { installEnvbakeLtc } from './{name}';
//   RectAreaLightUniformsLib.init(); installEnvbakeLtc(THREE);
export function installEnvbakeLtc(THREE) {
  const texture = (data, type) => {
    const t = new THREE.DataTexture(data, SIZE, SIZE, THREE.RGBAFormat, type, THREE.UVMapping,
      THREE.ClampToEdgeWrapping, THREE.ClampToEdgeWrapping, THREE.LinearFilter,
      THREE.NearestFilter, 1);
    t.needsUpdate = true;
    return t;
  };
  const half = (data) => Uint16Array.from(data, (x) => THREE.DataUtils.toHalfFloat(x));
  THREE.UniformsLib.LTC_FLOAT_1 = texture(LTC_MAT_1, THREE.FloatType);
  THREE.UniformsLib.LTC_FLOAT_2 = texture(LTC_MAT_2, THREE.FloatType);
  THREE.UniformsLib.LTC_HALF_1 = texture(half(LTC_MAT_1), THREE.HalfFloatType);
  THREE.UniformsLib.LTC_HALF_2 = texture(half(LTC_MAT_2), THREE.HalfFloatType);
}
"""


def _array(values):
    """The shortest decimal that reads back as each float32."""
    return ",".join(str(v) for v in np.asarray(values, np.float32).ravel())


def encode_ltc_module(tables, version, name="ltc.js"):
    """The text of the module for the two LTC tables (N, N, 4)."""
    t1, t2 = (np.asarray(t, np.float32)[..., :4] for t in tables)
    size = t1.shape[0]
    return (f"// envbake {version}: the LTC tables of GGX (height-correlated Smith, cosine "
            f"included, F = 1) for\n// three.js's RectAreaLight, {size} x {size} RGBA in "
            "RectAreaLightTexturesLib's layout: texel (a, t) at\n// index 4 (t N + a), column a: "
            "roughness a/(N-1), row t: sqrt(1 - NoV) = t/(N-1).\n"
            f"export const SIZE = {size};\n"
            f"export const LTC_MAT_1 = new Float32Array([{_array(t1)}]);\n"
            f"export const LTC_MAT_2 = new Float32Array([{_array(t2)}]);\n"
            + _INSTALL.replace("{name}", name))
