"""bake --target playcanvas, rendered by PlayCanvas itself (npm playcanvas): its texture loader
reads NAME_envAtlas.png as an RGBP texture for scene.envAtlas and its StandardMaterial shader
lights a row of dielectric and a row of gold spheres (gloss 1 .. 0) with it, in headless
Chromium (tests/browser/playcanvas_spheres.html, served on 127.0.0.1; autoRender off, each
frame requested). The picture must match the same spheres lit by PlayCanvas's own
EnvLighting.generateAtlas of the same HDR in the same page, and a mirrored atlas must not.

PlayCanvas's own atlas is read back from the GPU and checked by `envbake check` against the
definitions: its level 0 agrees (so PlayCanvas lays out, orients and seams its atlas as
envbake's reader and writer assume), its GGX levels (a 1024-sample estimate from a 128^2
cube) are several percent off, envbake's are not; so the tolerance allows for PlayCanvas's
error, not envbake's."""
import base64
import json
import shutil
import urllib.parse

import numpy as np
import pytest

from envbake.io import playcanvas_atlas as pa

from browser_client import assert_clean, drive, png_pixels, serve
from conftest import invoke
from engine_scenes import engine_folder, sphere_differences, sphere_discs

PLAYCANVAS = "playcanvas"          # .ci/run installs playcanvas@2.23.3
# mean |difference| over a sphere's inner disc, in 8-bit levels, every sphere. Measured
# (docs/engines.md): envbake's atlas against PlayCanvas's own at most 6.6 (the dielectric row
# 3.9, PlayCanvas's ambient being 5% brighter than exact; rough gold, its GGX levels being
# 8-16% off); a mirrored atlas 22 to 40.
TOLERANCE = 8.0
SKY_TOLERANCE = 1.5        # mean over the whole picture, each skybox view


def mirrored(atlas_png):
    """The atlas of the environment mirrored in x: each rect's panorama flipped in u, its
    seams made again (what `bake --target playcanvas --mirror x` writes)."""
    rgbp = pa.rgbp_encode(pa.read_rgbp_png(atlas_png), warn=False)
    out = rgbp.copy()
    for rect in [*pa.SHINY, *pa.GGX.values(), pa.AMBIENT]:
        x, y, w, h = rect
        inner = rgbp[y + 1:y + h - 1, x + 1:x + w - 1][:, ::-1]
        out[y:y + h, x:x + w] = pa.with_seam(inner)
    return out


def check_rows(folder, source):
    """{label: mean %} of `envbake check` on a bake folder's envAtlas."""
    r = invoke("check", folder, "-s", source, "--json", "--samples", 256, "--kind", "specular")
    assert r.exit_code in (0, 1), r.stderr
    return {row["label"]: row["mean"] for row in json.loads(r.stdout)["figures"]
            if row["file"].endswith("_envAtlas.png")}


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    folder, hdr = engine_folder(tmp_path_factory, "playcanvas_spheres.html", [PLAYCANVAS], "playcanvas")
    r = invoke("bake", hdr, "-o", folder / "target", "--target", "playcanvas", "-q")
    assert r.exit_code == 0, r.stderr
    pa.write_rgbp_png(folder / "mirrored.png", mirrored(folder / "target" / "spot_envAtlas.png"))
    atlases = [{"name": "target", "url": "target/spot_envAtlas.png"},
               {"name": "mirrored", "url": "mirrored.png"}]
    with serve(folder) as base:
        report = drive(f"{base}index.html?hdr=spot.hdr&skybox=target/spot_skybox.png"
                       f"&atlases={urllib.parse.quote(json.dumps(atlases))}",
                       [{"wait": "window.playcanvasReady === true || !!window.playcanvasError"},
                        {"eval": "window.playcanvasError || null"},
                        {"eval": "JSON.stringify(window.playcanvasPictures || null)"},
                        {"eval": "JSON.stringify(window.playcanvasInfo || null)"},
                        {"eval": "window.playcanvasOwnAtlas || null"}], str(folder))
    assert_clean(report, base, "playcanvas")
    pictures = {name: png_pixels(url, folder / f"playcanvas_{name}.png")
                for name, url in json.loads(report["results"][2]).items()}
    info = json.loads(report["results"][3])
    # PlayCanvas's own atlas, as read back, in a copy of the target bake for envbake check
    own = np.frombuffer(base64.b64decode(report["results"][4]), np.uint8).reshape(pa.SIZE, pa.SIZE, 4)
    shutil.copytree(folder / "target", folder / "own")
    pa.write_rgbp_png(folder / "own" / "spot_envAtlas.png", own)
    return pictures, info, folder, hdr


def test_playcanvas_renders_the_target_like_its_own_atlas(renders):
    pictures, info, folder, _ = renders
    diff = sphere_differences(pictures["target"], pictures["own"], sphere_discs())
    assert max(diff.values()) <= TOLERANCE, (diff, folder)
    assert pictures["target"].mean() > 40                     # the spheres are lit
    assert info["atlas"]["target"] == [512, 512, "rgbp", False] and info["webgl2"]


def test_a_mirrored_atlas_does_not_pass(renders):
    pictures, _, folder, _ = renders
    diff = sphere_differences(pictures["mirrored"], pictures["own"], sphere_discs())
    assert min(diff.values()) > 2 * TOLERANCE, (diff, folder)


@pytest.mark.parametrize("view", ["x", "nz", "y"])
def test_the_skybox_renders_like_playcanvass_own(renders, view):
    pictures, _, folder, _ = renders
    ours, own = (pictures[f"sky_{k}_{view}"].astype(float) for k in ("target", "own"))
    assert np.abs(ours - own).mean() <= SKY_TOLERANCE and own.mean() > 40, folder


def test_playcanvass_own_atlas_is_laid_out_as_envbake_reads_it_and_less_accurate(renders):
    _, _, folder, hdr = renders
    ours, own = check_rows(folder / "target", hdr), check_rows(folder / "own", hdr)
    assert own["0"] < 1.0 and own["seams continue the rects"] < 0.5, own
    for level in pa.GGX_LEVELS:
        label = f"{pa.ggx_roughness(level):.3g}"
        assert ours[label] < 0.5 and own[label] > 1.5 + 2 * ours[label], (label, ours, own)
    assert ours["E/pi (ambient)"] < 0.5 and own["E/pi (ambient)"] > 2.0, (ours, own)


def test_the_target_files(renders):
    *_, folder, _ = renders
    manifest = json.loads((folder / "target" / "manifest.json").read_text())
    assert manifest["target"]["name"] == "playcanvas" and manifest["target"]["levels"] == 7
    assert np.allclose(manifest["target"]["frame"], np.diag([-1, 1, -1]))
    atlas = [o for o in manifest["outputs"] if o["kind"] == "playcanvas_atlas"][0]
    assert atlas["roughness_per_level"] == [0.0] + [1 - np.log2(max(1, 2048 >> 2 * l)) / 11 for l in range(1, 7)]
    data = (folder / "target" / "spot_envAtlas.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and b"sRGB" not in data and b"gAMA" not in data
    assert pa.read_rgbp_png(folder / "target" / "spot_envAtlas.png").max() == pa.RGBP_MAX   # the sun
