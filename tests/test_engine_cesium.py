"""bake --target cesium, rendered by CesiumJS itself (npm cesium): ImageBasedLighting reads
NAME_specular.ktx2 through Cesium's KTX2 loader and takes the nine rows of NAME_sh.js as
Cartesian3s, and Cesium's own glTF pipeline and PBR shader draw a glTF of the sphere grid
(tests/engine_scenes.py), in headless Chromium (tests/browser/cesium_spheres.html, served on
127.0.0.1; no globe, imagery, terrain or Ion token).

The reference is envbake's preview of the same bake: its terms (the chain read at lod =
roughness (L - 1), E/pi from the SH, envbake's split-sum LUT) at each pixel centre,
combined as Cesium's shader combines them (ImageBasedLightingStageFS.glsl): the
roughness-dependent Fresnel of Fdez-Aguera, F = F0 + (max(1 - r, F0) - F0)(1 - n.v)^5, and its
multiple-scattering term, FssEss = F A + B, Ems = 1 - A - B, Favg = F0 + (1 - F0)/21,
FmsEms = FssEss Favg Ems / (1 - Favg Ems), colour = P FssEss + E/pi (FmsEms + (1 - FssEss -
FmsEms) albedo); then Cesium's output, PBR Neutral tone mapping and x^(1/2.2). So every
sphere is compared, gold at roughness 1 included. A mirrored bake, a chain with Filament's
roughness per level (what cmgen, which Cesium's documentation points to, writes) and SH x pi
must fail."""
import json
import urllib.parse

import numpy as np
import pytest

from envbake.io import ktx1, ktx2
from envbake.pipeline.jobs import brdf_lut
from envbake.render.preview import BakeData

from browser_client import assert_clean, drive, png_pixels, save_png, serve
from conftest import invoke
from engine_scenes import (GOLD, engine_folder, preview_terms, sphere_differences, sphere_discs,
                           spheres_glb)

CESIUM = "cesium"          # .ci/run installs cesium@1.145.0
# mean |difference| over a sphere's inner disc, in 8-bit levels, every sphere. Measured
# (docs/engines.md): at most 1.0; mirrored, Filament's mapping and SH x pi fail by far more.
TOLERANCE = 1.0
SIZE = 128
DIELECTRIC_F0 = 0.04


def pbr_neutral(colour):
    """Khronos' PBR Neutral tone mapping (Cesium's czm_pbrNeutralTonemapping)."""
    c = np.asarray(colour, np.float64)
    x = c.min(-1, keepdims=True)
    c = c - np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    peak = c.max(-1, keepdims=True)
    start, desaturation = 0.8 - 0.04, 0.15
    d = 1.0 - start
    new_peak = 1.0 - d * d / (np.maximum(peak, start) + d - start)
    g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0)
    compressed = c * new_peak / np.maximum(peak, 1e-9) * (1 - g) + new_peak * g
    return np.where(peak < start, c, compressed)


def cesium_shading(terms):
    """The preview's terms combined by Cesium's IBL shader, tone mapped as Cesium writes its
    canvas without HDR: 8-bit (H, W, 3)."""
    NoV = terms["NoV"][..., None]
    r = terms["roughness"][..., None]
    A, B = terms["lut"][..., :1], terms["lut"][..., 1:]
    height = NoV.shape[0]
    f0 = np.where(np.arange(height)[:, None, None] < height // 2, DIELECTRIC_F0, np.array(GOLD))
    albedo = np.where(np.arange(height)[:, None, None] < height // 2, 1.0, 0.0)
    fresnel = f0 + (np.maximum(1.0 - r, f0) - f0) * (1.0 - NoV) ** 5
    fss_ess = fresnel * A + B
    ems = 1.0 - A - B
    f_avg = f0 + (1.0 - f0) / 21.0
    fms_ems = fss_ess * f_avg * ems / (1.0 - f_avg * ems)
    colour = terms["chain"] * fss_ess + terms["irradiance"] * (fms_ems + (1.0 - fss_ess - fms_ems) * albedo)
    out = np.round(np.clip(pbr_neutral(colour), 0, 1) ** (1 / 2.2) * 255)
    return np.where(terms["inside"][..., None], out, 0)           # the page's background: black


def _module(rows, specular):
    return (f"export const specularEnvironmentMaps = new URL({json.dumps(specular)}, import.meta.url).href;\n"
            f"export const sphericalHarmonicCoefficients = {json.dumps(np.asarray(rows).tolist())};\n")


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    folder, hdr = engine_folder(tmp_path_factory, "cesium_spheres.html", [CESIUM, "Build", "Cesium"], "cesium")
    # Cesium turns a glTF's +Z (forward) to its +X and +Y (up) to its +Z: columns along the
    # glTF's +Z run along Cesium's +X, left to right in this view
    spheres_glb(str(folder / "spheres.glb"), column=(0, 0, 1))
    bakes = {"target": ("--target", "cesium"), "mirrored": ("--target", "cesium", "--mirror", "x"),
             "filament": ("--target", "filament", "--rotate", 180)}
    for name, options in bakes.items():
        r = invoke("bake", hdr, "-o", folder / name, "--size", SIZE, "--window", "none", "-q", *options)
        assert r.exit_code == 0, r.stderr
    # Filament's levels (r = 1 - sqrt(1 - l/(L-1))) in Cesium's frame, as a Cesium KTX2
    levels = [lv[..., :3] for lv in ktx1.read_ktx1(str(folder / "filament" / "spot_ibl.ktx")).levels]
    (folder / "filament.ktx2").write_bytes(ktx2.encode_ktx2(levels, "rgba16f", cube=True))
    doc = json.loads((folder / "target" / "spot_sh.json").read_text())
    rows = np.asarray(doc["sphericalHarmonicCoefficients"])
    (folder / "pi.js").write_text(_module(rows * np.pi, "target/spot_specular.ktx2"))
    pages = [{"name": "target", "sh": "target/spot_sh.js"},
             {"name": "mirrored", "sh": "mirrored/spot_sh.js"},
             {"name": "filament", "sh": "target/spot_sh.js", "ktx": "filament.ktx2"},
             {"name": "pi", "sh": "pi.js"}]
    with serve(folder) as base:
        report = drive(f"{base}index.html?bakes={urllib.parse.quote(json.dumps(pages))}",
                       [{"wait": "window.cesiumReady === true || !!window.cesiumError"},
                        {"eval": "window.cesiumError || null"},
                        {"eval": "JSON.stringify(window.cesiumPictures || null)"},
                        {"eval": "JSON.stringify(window.cesiumInfo || null)"}], str(folder))
    assert_clean(report, base, "cesium")
    shots = json.loads(report["results"][2])
    pictures = {name: png_pixels(url, folder / f"cesium_{name}.png") for name, url in shots.items()}
    info = json.loads(report["results"][3])
    manifest = json.loads((folder / "target" / "manifest.json").read_text())
    data = BakeData(specular=[lv[..., :3] for lv in ktx2.read_ktx2(folder / "target" / "spot_specular.ktx2").levels],
                    irradiance_sh=np.asarray(manifest["outputs"][0]["coefficients"][0]["irradiance"]),
                    lut=brdf_lut(size=128), source=str(hdr))
    reference = cesium_shading(preview_terms(data))
    save_png(reference, folder / "reference.png")
    discs = sphere_discs()
    return pictures, reference, discs, info, rows, folder


def test_cesium_renders_the_target_like_envbakes_preview(renders):
    pictures, reference, discs, info, rows, folder = renders
    diff = sphere_differences(pictures["target"], reference, discs)
    assert max(diff.values()) <= TOLERANCE, (diff, folder)
    assert pictures["target"].mean() > 40                     # the spheres are lit
    bake = info["bakes"]["target"]
    assert bake["levels"] == 5 and bake["size"] == SIZE and info["webgl2"]
    assert np.allclose(bake["sh"], rows, rtol=1e-12)          # the module's rows, as written


@pytest.mark.parametrize("name", ["mirrored", "filament", "pi"])
def test_a_broken_bake_does_not_pass(renders, name):
    pictures, reference, discs, *_, folder = renders
    diff = sphere_differences(pictures[name], reference, discs)
    assert max(diff.values()) > 2.5 * TOLERANCE, (name, diff, folder)


def test_the_target_files(renders):
    *_, rows, folder = renders
    manifest = json.loads((folder / "target" / "manifest.json").read_text())
    assert manifest["target"]["name"] == "cesium"
    assert np.allclose(manifest["target"]["frame"], np.eye(3))
    spec = ktx2.read_ktx2(folder / "target" / "spot_specular.ktx2")
    assert spec.format == "rgba16f" and spec.supercompression is None and len(spec.levels) == 5
    record = [o for o in manifest["outputs"] if o["kind"] == "specular"][0]
    assert record["roughness_per_level"] == [i / 4 for i in range(5)]
    module = (folder / "target" / "spot_sh.js").read_text()
    assert "new URL(\"spot_specular.ktx2\", import.meta.url)" in module
    text = module.split("sphericalHarmonicCoefficients = ", 1)[1].rsplit(";", 1)[0]
    assert np.array_equal(np.asarray(json.loads(text)), rows)
