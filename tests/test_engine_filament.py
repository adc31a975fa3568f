"""bake --target filament, rendered by Filament itself (npm filament, its WebAssembly build):
Engine.createIblFromKtx1 reads NAME_ibl.ktx, its "sh" key goes to IndirectLight.Builder's
irradianceSh (the loader parses it and leaves that to the caller), and gltfio's ubershaders
shade a glTF of the sphere grid (tests/engine_scenes.py), in headless Chromium
(tests/browser/filament_spheres.html, served on 127.0.0.1). The picture must match envbake's
CPU preview of the same scene where the two BRDFs agree: the dielectric row and gold up to
roughness 0.4. Filament adds multiple-scattering energy compensation (1 + F0 (1/E_ss - 1)),
which brightens rough metal: gold at roughness 0.6, 0.8, 1 comes out 1.2x, 1.7x, 3.1x the
preview (1/E_ss of envbake's LUT: 1.2, 1.6, 2.5), measured, not tested. A bake in envbake's own
frame, one with envbake's linear roughness mapping and one with SH off by pi must fail."""
import os
import shutil

import numpy as np
import pytest

from envbake.io import dds, ktx1

from browser_client import assert_clean, drive, png_pixels, save_png, serve
from clients import node_package
from conftest import invoke
from engine_scenes import COLS, preview_pixels, sphere_differences, spheres_glb, spot_environment

HERE = os.path.dirname(os.path.abspath(__file__))
FILAMENT = "filament"          # .ci/run installs filament@1.53.4
# mean |difference| over a sphere's inner disc, in 8-bit levels, on the spheres where the BRDFs
# agree. Measured (README): at most 3.8; envbake's own frame 33 to 80, the linear mapping 7.8
# to 14.8 on gold, SH x pi 34.5 on the dielectric row.
TOLERANCE = 5.0
AGREE = [(0, c) for c in range(COLS)] + [(1, 0), (1, 1), (1, 2)]


def _sh_text(rows):
    return "".join(" ".join(f"{v:.9g}" for v in row) + "\n" for row in rows)


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    folder = tmp_path_factory.mktemp("filament")
    shutil.copy(os.path.join(HERE, "browser", "filament_spheres.html"), folder / "index.html")
    os.symlink(node_package(FILAMENT), folder / "filament")
    spheres_glb(str(folder / "spheres.glb"), mirror_x=True)
    hdr = spot_environment(str(folder / "spot.hdr"))
    bakes = {"target": ("--target", "filament"), "turned": ("--target", "filament", "--rotate", 180),
             "linear": ("--rotate", 180), "plain": ()}
    for name, options in bakes.items():
        r = invoke("bake", hdr, "-o", folder / name, "--window", "none", "-q", *options)
        assert r.exit_code == 0, r.stderr
    good = ktx1.read_ktx1(str(folder / "target" / "spot_ibl.ktx"))
    sh = np.array(good.key_values["sh"].split(), float).reshape(9, 3)
    linear = [lv[..., :3] for lv in dds.read_dds(str(folder / "linear" / "specular.dds")).levels]
    (folder / "linear.ktx").write_bytes(ktx1.encode_ktx1(linear, "r11g11b10f", {"sh": _sh_text(sh)}))
    (folder / "pi.ktx").write_bytes(ktx1.encode_ktx1(good.levels, "r11g11b10f",
                                                     {"sh": _sh_text(sh * np.pi)}))
    pages = {"target": "target/spot_ibl.ktx", "turned": "turned/spot_ibl.ktx",
             "linear": "linear.ktx", "pi": "pi.ktx"}
    pictures = {}
    with serve(folder) as base:
        for name, url in pages.items():
            report = drive(f"{base}index.html?ibl={url}",
                           [{"wait": "window.filamentReady === true || !!window.filamentError"},
                            {"eval": "window.filamentError || null"},
                            {"eval": "JSON.stringify(window.filamentInfo || null)"},
                            {"canvas": "#c"}], str(folder))
            assert_clean(report, base, name)        # no "not an expected format" warning
            pictures[name] = png_pixels(report["results"][3], folder / f"filament_{name}.png")
            if name == "target":
                import json
                info = json.loads(report["results"][2])
                assert info["levels"] == len(good.levels)
                assert np.allclose(np.reshape(info["sh"], (9, 3)), sh, rtol=1e-6)
    preview, discs = preview_pixels(str(folder / "plain"), encode="srgb")
    save_png(preview, folder / "preview.png")
    return pictures, preview, discs, folder


def test_filament_renders_the_target_like_envbakes_preview(renders):
    pictures, preview, discs, folder = renders
    diff = sphere_differences(pictures["target"], preview, discs)
    assert max(diff[k] for k in AGREE) <= TOLERANCE, (diff, folder)
    assert pictures["target"].mean() > 40


@pytest.mark.parametrize("name", ["turned", "linear", "pi"])
def test_a_broken_bake_does_not_pass(renders, name):
    pictures, preview, discs, folder = renders
    diff = sphere_differences(pictures[name], preview, discs)
    assert max(diff[k] for k in AGREE) > 1.4 * TOLERANCE, (name, diff, folder)


def test_the_target_files(renders):
    *_, folder = renders
    import json
    manifest = json.loads((folder / "target" / "manifest.json").read_text())
    assert manifest["target"]["name"] == "filament"
    assert np.allclose(manifest["target"]["frame"], np.diag([-1, 1, -1]))
    ibl = ktx1.read_ktx1(str(folder / "target" / "spot_ibl.ktx"))
    sky = ktx1.read_ktx1(str(folder / "target" / "spot_skybox.ktx"))
    assert ibl.format == sky.format == "r11g11b10f" and len(sky.levels) == 1
    r = manifest["outputs"][1]["roughness_per_level"]
    levels = len(r)
    assert all(abs(v * (2 - v) - i / (levels - 1)) < 1e-12 for i, v in enumerate(r))
