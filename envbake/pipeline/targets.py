"""Engine targets: `bake --target babylon|filament|bevy|...` writes what each engine's own loader
and shader expect, so the files render in it as they are. The facts, from each engine's source:

    +----------+-----------------+---------------------------+-----------------------------+
    | target   | frame (engine   | level l of L holds        | files                       |
    |          | = F envbake)    |                           |                             |
    +----------+-----------------+---------------------------+-----------------------------+
    | babylon  | z negated: left | alpha_l = 2^(l/s)/N, s =  | NAME.env (RGBD PNGs, the    |
    |          | handed, +Y up   | 0.8, level 0 a mirror;    | spherical polynomial), and  |
    |          |                 | L = log2 N + 1            | NAME.dds, the same chain    |
    | filament | turned 180 deg  | r_l = 1 - sqrt(1 - l/(L-1)) | NAME_ibl.ktx (KTX1, the   |
    |          | about +Y        | (lod = (L-1) r (2 - r))   | chain, key "sh"), and       |
    |          |                 |                           | NAME_skybox.ktx             |
    | bevy     | z negated       | r_l = l/(L-1)             | NAME_diffuse.ktx2 (E/pi),   |
    |          | (cube lookups   |                           | NAME_specular.ktx2; rgb9e5  |
    |          | at (x, y, -z))  |                           | + Zstandard                 |
    | gltf     | z negated       | alpha_l = N^(l/(L-1) - 1),| OUT.glb or OUT.gltf with an |
    |          | (Babylon's      | level 0 a mirror          | EXT_lights_image_based light|
    |          | scene)          | (gltf_target.py)          | (gltf_target.py)            |
    | cesium   | envbake's (Cesi-| r_l = l/(L-1) (lod = r    | NAME_specular.ktx2 (rgba16f)|
    |          | um: yUpToZUp x  | (L - 1))                  | NAME_sh.json, NAME_sh.js    |
    |          | reference frame)|                           | (pre-scaled E/pi SH)        |
    | playcanv | turned 180 deg  | level 0, GGX l = 1..6 at  | NAME_envAtlas.png (512^2    |
    | as       | about +Y        | r = 2l/11 (lod 5(1-gloss))| RGBP), NAME_skybox.png      |
    +----------+-----------------+---------------------------+-----------------------------+

Babylon.js 9: pbrBlockReflection.fx takes lod = s log2(N alphaG) with alphaG = r^2 + 0.0005
(pbrHelperFunctions.fx, MINIMUMVARIANCE) and s = lodGenerationScale, which HDRFiltering
(hdrFiltering.ts) prefilters at alpha = 2^(lod/s)/N, lod 0 unfiltered; the scene is
left-handed. Filament: lod = iblRoughnessOneLevel * r (2 - r) (cmgen's
lodToPerceptualRoughness inverted), irradianceSh takes cmgen's pre-scaled SH (each E/pi
coefficient times its basis constant, so sum sh_k P_k(n) = E/pi with P = 1, y, z, x, xy, yz,
3z^2 - 1, zx, x^2 - y^2). Bevy 0.15+: environment_map.wgsl samples both maps at
vec3(N.xy, -N.z) / vec3(R.xy, -R.z), radiance_level = r * (textureNumLevels - 1), and
multiplies the diffuse map by the diffuse colour (it holds E/pi, as glTF-IBL-Sampler's
Lambertian output); bevy_image's ktx2.rs reads cube KTX2 (faceCount 6) with every level,
Zstandard-supercompressed or not. CesiumJS and PlayCanvas: docs/engines.md (and
io/cesium_sh.py, io/playcanvas_atlas.py).
"""
import math
import os
from dataclasses import dataclass

import numpy as np

from ..errors import UsageError
from ..io import babylon_env, cesium_sh, ktx1, playcanvas_atlas
from ..io.atomic import write_bytes
from ..lighting.roughness import level_roughness
from ..lighting.specular import default_levels
from .outputs import write_cube

BABYLON_LOD_SCALE = 0.8
BABYLON_MIN_VARIANCE = 0.0005
# the SH basis constants of SPEC.md: Y_k = CONSTANT_k P_k(x, y, z)
SH_CONSTANTS = np.array([0.5 / math.sqrt(math.pi)] + [math.sqrt(3 / (4 * math.pi))] * 3
                        + [math.sqrt(15 / (4 * math.pi))] * 2 + [math.sqrt(5 / (16 * math.pi))]
                        + [math.sqrt(15 / (4 * math.pi)), math.sqrt(15 / (16 * math.pi))])


@dataclass(frozen=True)
class Target:
    name: str
    frame: tuple             # rows of F: engine direction = F @ envbake direction
    mapping: str             # in words, for the manifest
    cube_format: str
    convention: str = None   # gltf: whose reading of EXT_lights_image_based (gltf_target.py)
    world: str = ""          # the engine's world in words, when `frame` alone does not say it


TARGETS = {
    "babylon": Target("babylon", ((1, 0, 0), (0, 1, 0), (0, 0, -1)),
                      "Babylon.js lodGenerationScale 0.8: alpha = 2^(l/0.8)/N (capped at 1), "
                      "level 0 unfiltered, levels down to 1 x 1", "rgba16f"),
    "filament": Target("filament", ((-1, 0, 0), (0, 1, 0), (0, 0, -1)),
                       "Filament's lodToPerceptualRoughness, r = 1 - sqrt(1 - l/(L-1))",
                       "r11g11b10f"),
    "bevy": Target("bevy", ((1, 0, 0), (0, 1, 0), (0, 0, -1)),
                   "linear perceptual roughness, r = l/(L-1) (Bevy's radiance_level)", "rgb9e5"),
    "gltf": Target("gltf", ((1, 0, 0), (0, 1, 0), (0, 0, -1)),
                   "Babylon.js's EXT_lights_image_based loader, lodGenerationScale (L-1)/log2 N: "
                   "alpha = N^(l/(L-1) - 1), level 0 unfiltered", "rgbd png", "babylon"),
    "cesium": Target("cesium", ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
                     "linear perceptual roughness, r = l/(L-1) (Cesium's lod = roughness x "
                     "maximumMipmapLevel, L - 1)", "rgba16f",
                     world="CesiumJS looks the cube and the SH up at yUpToZUp x (the direction in a "
                     "model's reference frame, Z up; Model.js): the files are in envbake's frame "
                     "with +Y the reference frame's up (+Z), -Z its +Y (north, in an "
                     "east-north-up frame), +X its +X (east)"),
    "playcanvas": Target("playcanvas", playcanvas_atlas.PANORAMA_FRAME,
                         "PlayCanvas's envAtlas: level 0 unfiltered (and its mips), GGX level l = "
                         "1..6 at roughness 2l/11 (specularPower 2048 >> 2l; 1 at l = 6), read at "
                         "level 5 (1 - gloss)", "rgbp",
                         world="PlayCanvas's world (right-handed, +Y up) is envbake's turned 180 degrees "
                         "about +Y; each rect of the envAtlas is a panorama whose texel (u, v), "
                         "envbake's latlong direction e, is PlayCanvas's direction "
                         "(-e.x, e.y, -e.z)"),
}
GLTF_SPEC = Target("gltf", ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
                   "EXT_lights_image_based's text: levels even in roughness, r = l/(L-1)",
                   "rgbd png", "spec")


def target_for(name, gltf_convention=None):
    if name not in TARGETS:
        raise UsageError(f"--target {name!r}: use one of {', '.join(TARGETS)}")
    if gltf_convention is not None and name != "gltf":
        raise UsageError(f"--gltf-convention goes with --target gltf, not --target {name}")
    if gltf_convention not in (None, "babylon", "spec"):
        raise UsageError(f"--gltf-convention {gltf_convention!r}: use babylon or spec")
    return GLTF_SPEC if name == "gltf" and gltf_convention == "spec" else TARGETS[name]


def levels_for(target, size, levels=None):
    """The chain's level count: Babylon.js reads every level down to 1 x 1; a glTF light
    (Babylon's loader) by default every level down to 4 x 4, where alpha = 1 (the level
    spacing in alpha then near Babylon's own 2^1.25: docs/engines-gltf.md); PlayCanvas's
    atlas holds level 0 and six GGX levels."""
    if target.name == "playcanvas":
        if levels not in (None, 7):
            raise UsageError(f"--levels {levels}: PlayCanvas's envAtlas holds 7 levels (level 0 "
                             "and GGX levels 1 to 6); leave --levels out")
        return 7
    if target.name == "babylon":
        full = size.bit_length()
        if levels not in (None, full):
            raise UsageError(f"--levels {levels}: Babylon.js reads all {full} levels of a {size} "
                             "face (down to 1 x 1); leave --levels out")
        return full
    if target.name == "gltf":
        if size < 2:
            raise UsageError(f"--size {size}: a glTF light needs a face of at least 2 texels")
        levels = max(2, size.bit_length() - 2) if levels is None else levels   # down to 4 x 4
        if not 2 <= levels <= size.bit_length():
            raise UsageError(f"--levels {levels}: a glTF light of a {size} face has 2 to "
                             f"{size.bit_length()} levels (the loader divides by levels - 1)")
        return levels
    return default_levels(size) if levels is None else levels


def roughness_for(target, size, levels):
    """Perceptual roughness of each level of the target's chain."""
    if target.name == "babylon":
        out = [0.0]
        for level in range(1, levels):
            alpha = 2.0 ** (level / BABYLON_LOD_SCALE) / size
            out.append(math.sqrt(min(1.0, alpha)))
        return out
    if target.convention == "babylon":
        from .gltf_target import babylon_roughness
        return babylon_roughness(size, levels)
    if target.name == "playcanvas":
        return [0.0] + [playcanvas_atlas.ggx_roughness(level) for level in playcanvas_atlas.GGX_LEVELS]
    mapping = "filament" if target.name == "filament" else "envbake"
    return [level_roughness(mapping, level, levels) for level in range(levels)]


def file_names(target, stem):
    return {"babylon": [f"{stem}.env", f"{stem}.dds"],
            "filament": [f"{stem}_ibl.ktx", f"{stem}_skybox.ktx"],
            "bevy": [f"{stem}_diffuse.ktx2", f"{stem}_specular.ktx2"],
            "cesium": [f"{stem}_specular.ktx2", f"{stem}_sh.json", f"{stem}_sh.js"],
            "playcanvas": [f"{stem}_envAtlas.png", f"{stem}_skybox.png"]}[target.name]


def filament_sh(irradiance):
    """cmgen's pre-scaled SH: E/pi coefficient k times basis constant k (9 rows)."""
    return np.asarray(irradiance, np.float64)[:9] * SH_CONSTANTS[:, None]


def filament_sh_text(irradiance):
    """The KTX key "sh" as cmgen writes it: one "r g b" line per coefficient."""
    return "".join(" ".join(f"{v:.9g}" for v in row) + "\n" for row in filament_sh(irradiance))


def write_target_files(target, out_dir, stem, chain, irradiance_cube, sh_rows, skybox,
                       cube_format=None, supercompress="zstd", source=None, window=None):
    """Write the engine's files into out_dir; returns their manifest records."""
    names = file_names(target, stem)
    paths = [os.path.join(out_dir, n) for n in names]
    fmt = cube_format or target.cube_format
    if target.name == "cesium":
        return _write_cesium(names, paths, chain, sh_rows, fmt, source, window)
    if target.name == "babylon":
        polynomial = babylon_env.babylon_polynomial(sh_rows)
        write_bytes(paths[0], babylon_env.encode_env(chain, polynomial, BABYLON_LOD_SCALE, paths[0]))
        write_cube(paths[1], [chain], fmt)
        return [{"file": names[0], "kind": "babylon_env", "container": "env", "version": 2,
                 "image_type": "image/png, RGBD", "face_size": chain[0].shape[1],
                 "levels": len(chain), "lod_generation_scale": BABYLON_LOD_SCALE,
                 "irradiance": "spherical polynomial of E/pi (Babylon's basis)",
                 "polynomial": polynomial},
                {"file": names[1], "kind": "specular", "container": "dds", "pixel_format": fmt,
                 "face_size": chain[0].shape[1], "levels": len(chain),
                 "loader": "CubeTexture.CreateFromPrefilteredData"}]
    if target.name == "filament":
        write_bytes(paths[0], ktx1.encode_ktx1(chain, fmt, {"sh": filament_sh_text(sh_rows)},
                                               paths[0]))
        write_bytes(paths[1], ktx1.encode_ktx1([skybox], fmt, {}, paths[1]))
        return [{"file": names[0], "kind": "specular", "container": "ktx1", "pixel_format": fmt,
                 "face_size": chain[0].shape[1], "levels": len(chain),
                 "key_values": {"sh": "cmgen's pre-scaled SH of E/pi, 9 lines r g b"},
                 "sh": filament_sh(sh_rows).tolist(),
                 "loader": "Engine.createIblFromKtx1; IndirectLight.Builder.irradianceSh(3, sh)"},
                {"file": names[1], "kind": "skybox", "container": "ktx1", "pixel_format": fmt,
                 "face_size": skybox.shape[1], "levels": 1, "loader": "Engine.createSkyFromKtx1"}]
    write_cube(paths[0], [[irradiance_cube]], fmt, supercompress=supercompress)
    write_cube(paths[1], [chain], fmt, supercompress=supercompress)
    return [{"file": names[0], "kind": "irradiance", "container": "ktx2", "pixel_format": fmt,
             "supercompression": supercompress or "none", "stores": "E/pi",
             "face_size": irradiance_cube.shape[1], "levels": 1,
             "loader": "EnvironmentMapLight.diffuse_map"},
            {"file": names[1], "kind": "specular", "container": "ktx2", "pixel_format": fmt,
             "supercompression": supercompress or "none", "face_size": chain[0].shape[1],
             "levels": len(chain), "loader": "EnvironmentMapLight.specular_map"}]


def _write_cesium(names, paths, chain, sh_rows, fmt, source, window):
    """NAME_specular.ktx2 (uncompressed, every level) and the SH as NAME_sh.json and NAME_sh.js."""
    from .._version import __version__
    write_cube(paths[0], [chain], fmt)
    coefficients = filament_sh(sh_rows)          # czm_sphericalHarmonics: cmgen's pre-scaled SH
    write_bytes(paths[1], cesium_sh.encode_json(coefficients, __version__, source, window).encode())
    write_bytes(paths[2], cesium_sh.encode_module(coefficients, __version__, source,
                                                  names[0]).encode())
    return [{"file": names[0], "kind": "specular", "container": "ktx2", "pixel_format": fmt,
             "supercompression": "none", "face_size": chain[0].shape[1], "levels": len(chain),
             "loader": "ImageBasedLighting.specularEnvironmentMaps (loadKTX2)"},
            {"file": names[1], "kind": "cesium_sh", "container": "json", "method": "sh",
             "bands": 3, "window": window, "stores": "E/pi", "evaluates": cesium_sh.EVALUATES,
             "sphericalHarmonicCoefficients": coefficients.tolist(),
             "loader": "ImageBasedLighting.sphericalHarmonicCoefficients (9 Cartesian3)"},
            {"file": names[2], "kind": "cesium_sh_module", "container": "js",
             "exports": ["specularEnvironmentMaps", cesium_sh.KEY],
             "note": "the rows of " + names[1] + ", and the cube's URL"}]


SKYBOX_MAX_WIDTH = 4096
# sub-samples a texel side of the atlas's level 0 and its mips, at least PANORAMA_SAMPLES and
# PANORAMA_SPAN across the panorama's width: a 510-wide panorama of a 512-wide latlong beats
# against its grid (4 x 4 bilinear sub-samples are 1% off the converged average on the forest
# HDRI, 8 x 8 0.35%), and the small mips need many more (a 30 x 14 mip of esplanade: 8 x 8
# 11% off, 35 x 35 0.5%, 70 x 70 0.1%)
PANORAMA_SAMPLES = 8
PANORAMA_SPAN = 2048


def panorama_samples(width, least=PANORAMA_SAMPLES, span=PANORAMA_SPAN):
    return max(least, -(-span // width))


def write_playcanvas(env, out_dir, stem, samples=None, source_size=None, clamp=None,
                     progress=None):
    """NAME_envAtlas.png and NAME_skybox.png of `env` (in PlayCanvas's frame); returns their
    manifest records. Every texel at its own direction (io/playcanvas_atlas.py): level 0 and
    its mips area-resampled from the source, the GGX levels by prefilter_directions, the
    ambient rect exact E/pi (a direct cosine convolution, as PlayCanvas's own Lambert rect
    estimates it), the seams continued; then RGBP. The skybox: the source itself when it is
    a latlong in this frame (at most SKYBOX_MAX_WIDTH wide), else resampled as `convert` does."""
    from ..lighting.harmonics import irradiance_at
    from ..lighting.specular import prefilter_directions
    from ..sphere.geometry import latlong_directions
    from ..sphere.resample import Source, to_latlong
    pa = playcanvas_atlas
    turn = np.asarray(pa.PANORAMA_FRAME, float)         # PlayCanvas direction = turn @ panorama
    panorama = Source(env.kind, env.pixels, env.lattice, turn.T @ env.frame)

    def directions(rect):
        w, h = pa.inner_size(rect)
        return latlong_directions(w, h).reshape(-1, 3) @ turn.T

    shiny = [to_latlong(panorama, *pa.inner_size(rect),
                        min_samples=panorama_samples(pa.inner_size(rect)[0])) for rect in pa.SHINY]
    if progress:
        progress(0, 1, 1)
    lobes = prefilter_directions(
        env, [(directions(pa.GGX[l]), pa.ggx_roughness(l)) for l in pa.GGX_LEVELS],
        samples=samples, source_size=source_size, clamp=clamp,
        progress=(lambda level, done, total: progress(level + 1, done, total)) if progress else None)
    ggx = {l: values.reshape(pa.inner_size(pa.GGX[l])[::-1] + (3,))
           for l, values in zip(pa.GGX_LEVELS, lobes)}
    ambient = irradiance_at(env, directions(pa.AMBIENT)).reshape(pa.inner_size(pa.AMBIENT)[::-1] + (3,))
    names = file_names(TARGETS["playcanvas"], stem)
    atlas_path, sky_path = (os.path.join(out_dir, n) for n in names)
    atlas = pa.assemble(shiny, ggx, ambient)
    pa.write_rgbp_png(atlas_path, pa.rgbp_encode(atlas, atlas_path))
    width = env.pixels.shape[1] if env.kind == "latlong" else 4 * env.pixels.shape[1]
    width = min(SKYBOX_MAX_WIDTH, max(4, width // 2 * 2))
    same = (env.kind == "latlong" and env.pixels.shape[1] == width
            and np.array_equal(panorama.frame, np.eye(3)))
    sky = env.pixels if same else to_latlong(panorama, width)
    pa.write_rgbp_png(sky_path, pa.rgbp_encode(sky, sky_path))
    rects = {"level 0 and its mips 1..5": pa.SHINY, **{f"GGX level {l}": pa.GGX[l] for l in pa.GGX_LEVELS},
             "ambient": pa.AMBIENT}
    return [{"file": names[0], "kind": "playcanvas_atlas", "container": "png",
             "pixel_format": "rgba8, RGBP (c = (rgb (8 - 7a))^2, at most 64)", "size": pa.SIZE,
             "layout": "equirect rects (x, y, w, h), row 0 first, each with a one-texel seam "
                       "continuing its panorama", "rects": rects,
             "levels": 1 + len(pa.GGX_LEVELS), "ambient": "exact E/pi (direct cosine convolution)",
             "loader": "scene.envAtlas = a texture asset of the PNG, {type: 'rgbp', mipmaps: false}"},
            {"file": names[1], "kind": "playcanvas_skybox", "container": "png",
             "pixel_format": "rgba8, RGBP", "size": [width, width // 2], "layout": "equirect",
             "loader": "scene.skybox = EnvLighting.generateSkyboxCubemap(the texture, "
                       "projection equirect)"}]
