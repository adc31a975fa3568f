"""bake --target gltf, rendered by Babylon.js's own glTF loader (EXT_lights_image_based's one
implementation) and PBR shader in headless Chromium (tests/browser/gltf_spheres.html, served on
127.0.0.1, every scene in one page load): a glTF model of two rows of spheres (white dielectric,
gold; roughness 0..1) baked with `--into`, as one .glb and as a .gltf with separate files. The
pictures must match the same model lit by Babylon.js's own prefiltering of the same HDR
(HDRCubeTexture, prefilterOnLoad) and envbake's CPU preview of the same scene; the same light
with its faces unflipped, with plain RGBD (no 1/2.2 before it) or with levels even in
roughness (the extension's text) must not, and without `intensity` it renders black. The files pass the Khronos glTF validator."""
import json
import os
import shutil
import subprocess

import numpy as np
import pytest

from envbake.io import gltf, gltf_ibl
from envbake.pipeline.inputs import read_cube_levels

from browser_client import assert_clean, drive, png_pixels, save_png, serve
from clients import node_package
from conftest import invoke
from engine_scenes import preview_pixels, sphere_differences, spheres_glb, spot_environment

HERE = os.path.dirname(os.path.abspath(__file__))
BABYLON, LOADERS = "babylonjs-928", "babylonjs-loaders-928"   # .ci/run: npm aliases of 9.28.0
VALIDATOR = "gltf-validator"                                   # .ci/run installs 2.0.0-dev.3.10
# mean |difference| over a sphere's inner disc, in 8-bit levels. Measured (docs/engines-gltf.md):
# the glTF light against Babylon.js's own prefiltering at most 2.49 (gold, roughness 0.8); the
# same light unflipped 33.1, as plain RGBD 56.2, with levels even in roughness 11.7; against
# envbake's preview at most 8.0, 4.4 over all spheres (Babylon's own prefiltering: 8.1, 3.7).
SAME_ENGINE = 3.0
PREVIEW_SPHERE, PREVIEW_MEAN = 11.0, 6.0
BROKEN = 1.5 * SAME_ENGINE


def light_fields(light):
    return {k: v for k, v in light.items() if k not in ("specularImages", "extras")}


def write_variant(model, path, light, levels, codec, drop=()):
    """The model lit by `light`'s fields (but `drop`) with `levels` written by `codec`."""
    fields = {k: v for k, v in light_fields(light).items() if k not in drop}
    doc, binary, files = gltf_ibl.add_light(model, path, fields,
                                            gltf_ibl.face_pngs(levels, codec, str(path)))
    gltf.write(str(path), doc, binary, files)


@pytest.fixture(scope="module")
def bakes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gltf")
    hdr = spot_environment(str(folder / "spot.hdr"))
    model = spheres_glb(str(folder / "spheres.glb"), mirror_x=True)   # Babylon's loader mirrors x
    for out, options in (("lit.glb", ("--target", "gltf", "--into", model)),
                         ("separate/lit.gltf", ("--target", "gltf", "--into", model)),
                         ("light.glb", ("--target", "gltf")),
                         ("linear", ("--mirror", "z", "--levels", "7")), ("plain", ())):
        r = invoke("bake", hdr, "-o", folder / out, "--window", "none", "-q", *options)
        assert r.exit_code == 0, r.stderr
    light, levels, _ = gltf_ibl.read_light(str(folder / "lit.glb"))
    spheres = gltf.read(model)
    babylon = gltf_ibl.CODECS["babylon"]
    write_variant(spheres, folder / "unflipped.glb", light, levels,
                  gltf_ibl.FaceCodec(babylon.power, babylon.gamma, flip=False))
    write_variant(spheres, folder / "plain_rgbd.glb", light, levels, gltf_ibl.FaceCodec(1.0, babylon.gamma))
    linear, _ = read_cube_levels(str(folder / "linear" / "specular.dds"))
    write_variant(spheres, folder / "even_roughness.glb", light, linear, babylon)
    write_variant(spheres, folder / "no_intensity.glb", light, levels, babylon, drop=("intensity",))
    return folder


@pytest.fixture(scope="module")
def renders(bakes):
    folder = bakes
    shutil.copy(os.path.join(HERE, "browser", "gltf_spheres.html"), folder / "index.html")
    shutil.copy(os.path.join(HERE, "browser", "babylon_grid.js"), folder)
    os.symlink(node_package(BABYLON), folder / "babylon")
    os.symlink(node_package(LOADERS), folder / "loaders")
    runs = {"own": ["hdr", "spheres.glb", "spot.hdr"], "glb": ["gltf", "lit.glb"],
            "gltf": ["gltf", "separate/lit.gltf"], "unflipped": ["gltf", "unflipped.glb"],
            "plain_rgbd": ["gltf", "plain_rgbd.glb"], "even_roughness": ["gltf", "even_roughness.glb"],
            "no_intensity": ["gltf", "no_intensity.glb"]}
    with serve(folder) as base:
        report = drive(f"{base}index.html?runs={json.dumps(list(runs.values()))}",
                       [{"wait": "window.babylonReady === true || !!window.babylonError",
                         "timeout": 120000 * len(runs)},
                        {"eval": "window.babylonError || null"}, {"eval": "window.pictures"},
                        {"eval": "window.infos"}], str(folder), timeout=120 * len(runs) + 180)
        assert_clean(report, base, "gltf_spheres")
    pictures = {name: png_pixels(url, folder / f"gltf_{name}.png")
                for name, url in zip(runs, report["results"][2])}
    infos = dict(zip(runs, report["results"][3]))
    preview, discs = preview_pixels(str(folder / "plain"))
    save_png(preview, folder / "preview.png")
    return pictures, infos, preview, discs, folder


def test_babylon_renders_the_gltf_light_like_its_own_prefiltering(renders):
    pictures, _, _, discs, folder = renders
    diff = sphere_differences(pictures["glb"], pictures["own"], discs)
    assert max(diff.values()) <= SAME_ENGINE, (diff, folder)
    same = sphere_differences(pictures["gltf"], pictures["glb"], discs)
    assert max(same.values()) <= 0.01, (same, folder)          # .gltf + files: the same light


@pytest.mark.parametrize("name", ["unflipped", "plain_rgbd", "even_roughness"])
def test_a_light_babylon_does_not_read_this_way_does_not_pass(renders, name):
    pictures, _, _, discs, folder = renders
    diff = sphere_differences(pictures[name], pictures["own"], discs)
    assert max(diff.values()) > BROKEN, (name, diff, folder)


def test_without_intensity_babylon_renders_black(renders):
    pictures, *_ = renders          # the loader multiplies the SH by light.intensity: NaN
    assert pictures["no_intensity"].max() == 0


def test_babylon_renders_the_gltf_light_like_envbakes_preview(renders):
    pictures, _, preview, discs, folder = renders
    diff = sphere_differences(pictures["glb"], preview, discs)
    assert max(diff.values()) <= PREVIEW_SPHERE and np.mean(list(diff.values())) <= PREVIEW_MEAN, (diff, folder)
    assert pictures["glb"].mean() > 40                       # the spheres are lit


def test_the_loader_reads_the_light_as_the_target_says(renders):
    _, infos, *_ = renders
    for name in ("glb", "gltf"):
        info = infos[name]
        assert info["version"] == "9.28.0" and info["spheres"] == 12, info
        assert info["size"] == 256 and info["lodGenerationScale"] == pytest.approx(6 / 8), info
        assert info["gammaSpace"] is True and info["level"] == 1, info     # raised to 2.2 again
    assert infos["own"]["gammaSpace"] is False


@pytest.mark.parametrize("name", ["lit.glb", "separate/lit.gltf", "light.glb"])
def test_the_khronos_validator_finds_no_error(bakes, name):
    issues = json.loads(subprocess.run(
        ["node", os.path.join(HERE, "browser", "gltf_validate.mjs"), node_package(VALIDATOR),
         str(bakes / name)], check=True, capture_output=True, text=True, timeout=120).stdout)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"][:5]
    codes = {m["code"] for m in issues["messages"]}
    assert codes <= {"UNSUPPORTED_EXTENSION", "UNUSED_OBJECT"}, codes    # it does not know the extension
