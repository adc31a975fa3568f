"""bake --target babylon, rendered by Babylon.js itself: its own loaders (a .env through
CubeTexture, the .dds through CubeTexture.CreateFromPrefilteredData) and its own PBR shader
draw a row of dielectric and a row of gold spheres, roughness 0..1, in headless Chromium
(tests/browser/babylon_spheres.html, served on 127.0.0.1). The pictures must match Babylon.js's
own prefiltering of the same HDR (HDRCubeTexture, prefilterOnLoad) and envbake's CPU preview of
the same scene; a mirrored bake, a bake with envbake's own roughness mapping and one whose
diffuse term is off by pi must not."""
import os
import shutil

import numpy as np
import pytest

from envbake.io import babylon_env

from browser_client import assert_clean, drive, png_pixels, save_png, serve
from clients import node_package
from conftest import invoke
from engine_scenes import preview_pixels, sphere_differences, spot_environment

HERE = os.path.dirname(os.path.abspath(__file__))
BABYLON = "babylonjs"          # .ci/run installs babylonjs@9.35.0
# mean |difference| over a sphere's inner disc, in 8-bit levels. Measured (README): envbake's
# .env and .dds against Babylon's own prefiltering at most 2.0 (a bake with envbake's linear
# roughness mapping: 6.2, mirrored: 42, diffuse x pi: 37); against envbake's preview at most
# 8.0, 4.4 over all spheres (Babylon's own prefiltering: 8.1 and 3.7; mirrored: 45 and 36).
SAME_ENGINE = 2.5
PREVIEW_SPHERE, PREVIEW_MEAN = 11.0, 6.0


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    folder = tmp_path_factory.mktemp("babylon")
    shutil.copy(os.path.join(HERE, "browser", "babylon_spheres.html"), folder / "index.html")
    shutil.copy(os.path.join(HERE, "browser", "babylon_grid.js"), folder)
    os.symlink(node_package(BABYLON), folder / "babylon")
    hdr = spot_environment(str(folder / "spot.hdr"))
    bakes = {"target": ("--target", "babylon"), "mirrored": ("--target", "babylon", "--mirror", "x"),
             "linear": ("--mirror", "z", "--levels", "9"), "plain": ()}
    for name, options in bakes.items():
        r = invoke("bake", hdr, "-o", folder / name, "--window", "none", "-q", *options)
        assert r.exit_code == 0, r.stderr
    with open(folder / "target" / "spot.env", "rb") as f:
        manifest, levels = babylon_env.decode_env(f.read())
    times_pi = {k: np.asarray(v) * np.pi for k, v in manifest["irradiance"].items()}
    (folder / "pi.env").write_bytes(babylon_env.encode_env(levels, times_pi, 0.8))
    pages = {"own": ("hdr", "spot.hdr"), "env": ("env", "target/spot.env"),
             "dds": ("dds", "target/spot.dds"), "mirrored": ("env", "mirrored/spot.env"),
             "linear": ("dds", "linear/specular.dds"), "pi": ("env", "pi.env")}
    pictures = {}
    with serve(folder) as base:
        for name, (kind, url) in pages.items():
            report = drive(f"{base}index.html?kind={kind}&url={url}",
                           [{"wait": "window.babylonReady === true || !!window.babylonError"},
                            {"eval": "window.babylonError || null"}, {"canvas": "#c"}], str(folder))
            assert_clean(report, base, name)
            pictures[name] = png_pixels(report["results"][2], folder / f"babylon_{name}.png")
    preview, discs = preview_pixels(str(folder / "plain"))
    save_png(preview, folder / "preview.png")
    return pictures, preview, discs, folder


@pytest.mark.parametrize("name", ["env", "dds"])
def test_babylon_renders_the_target_like_its_own_prefiltering(renders, name):
    pictures, _, discs, folder = renders
    diff = sphere_differences(pictures[name], pictures["own"], discs)
    assert max(diff.values()) <= SAME_ENGINE, (diff, folder)


@pytest.mark.parametrize("name", ["mirrored", "linear", "pi"])
def test_a_broken_bake_does_not_pass(renders, name):
    pictures, _, discs, folder = renders
    diff = sphere_differences(pictures[name], pictures["own"], discs)
    assert max(diff.values()) > 1.5 * SAME_ENGINE, (name, diff, folder)


def test_babylon_renders_the_target_like_envbakes_preview(renders):
    pictures, preview, discs, folder = renders
    diff = sphere_differences(pictures["env"], preview, discs)
    assert max(diff.values()) <= PREVIEW_SPHERE and np.mean(list(diff.values())) <= PREVIEW_MEAN, (diff, folder)
    wrong = sphere_differences(pictures["mirrored"], preview, discs)
    assert np.mean(list(wrong.values())) > 3 * PREVIEW_MEAN, (wrong, folder)
    assert pictures["env"].mean() > 40                     # the spheres are lit


def test_the_target_files(renders):
    *_, folder = renders
    import json
    manifest = json.loads((folder / "target" / "manifest.json").read_text())
    assert manifest["target"]["name"] == "babylon" and manifest["target"]["levels"] == 9
    env = [o for o in manifest["outputs"] if o["kind"] == "babylon_env"][0]
    assert env["roughness_per_level"][0] == 0 and env["lod_generation_scale"] == 0.8
    alpha = env["alpha_per_level"]
    assert abs(alpha[1] - 2 ** (1 / 0.8) / 256) < 1e-12 and alpha[-1] == 1.0
    data = (folder / "target" / "spot.env").read_bytes()
    assert data[:8] == babylon_env.MAGIC and data.count(b"\x89PNG") == 6 * 9
