"""Every convention envbake's outputs follow, in words: the `conventions` of manifest.json,
and (compacted to one line) the `envbake:conventions` key of every KTX2 file."""
import json

from ..lighting.harmonics import BASIS_SENTENCE

CONVENTIONS = {
    "world": "right-handed, +Y up; directions are unit vectors (x, y, z)",
    "cube_faces": "+X, -X, +Y, -Y, +Z, -Z (index 0..5); face texel (col i, row j) of an n x n face "
                  "has sc = 2(i+.5)/n - 1, tc = 2(j+.5)/n - 1 and looks along +X: (1, -tc, -sc), "
                  "-X: (-1, -tc, sc), +Y: (sc, 1, tc), -Y: (sc, -1, -tc), +Z: (sc, -tc, 1), "
                  "-Z: (-sc, -tc, -1); row 0 stored first (OpenGL / Direct3D cube maps as uploaded)",
    "latlong": "u = (1 + atan2(x, -z)/pi)/2, v = acos(y)/pi, row 0 at the top (cmft)",
    "sh_basis": BASIS_SENTENCE,
    "irradiance": "every irradiance map and the 'irradiance' SH rows store E/pi, the outgoing "
                  "radiance of a white Lambertian surface",
    "specular": "level i of L holds perceptual roughness i/(L-1), alpha = roughness^2; n = v = r; "
                "GGX D(h) (r.l) weighted mean of the radiance",
    "brdf_lut": "column c: NoV = (c+.5)/N; row r (row 0 first in the file): roughness (r+.5)/N, "
                "alpha = roughness^2; GGX, height-correlated Smith, Schlick Fresnel",
    "openexr_cube": "OpenEXR cube env maps (.exr, envmap = cube) hold OpenEXR's faces (ImfEnvmap): "
                    "pixel (i, j) of an n x n face has u = 2i/(n-1) - 1, v = 2j/(n-1) - 1 and looks "
                    "along +X: (1, -v, u), -X: (-1, -v, -u), +Y: (u, 1, -v), -Y: (u, -1, v), "
                    "+Z: (-u, -v, 1), -Z: (u, -v, -1); every texel computed at those directions",
}


def one_line():
    """The conventions as one line of JSON."""
    return json.dumps(CONVENTIONS, separators=(",", ":"), sort_keys=True)
