"""`envbake view`: one offline HTML page, opened from file:// in headless Chromium (WebGL2 on
SwiftShader), read back and held to the CPU renderings it claims to match: `preview`'s sphere
grid and `preview --area-light`'s floor (LTC). A page with a mirrored chain must fail."""
import base64
import json
import os
import re
import subprocess

import numpy as np
import pytest

from envbake.render.area_preview import render as area_render
from envbake.render.preview import load_bake, render_spheres, tonemap
from envbake.render.viewer import write_view

from browser_client import drive, png_pixels
from clients import executable
from conftest import DATA, invoke

# 8-bit sRGB levels, over the whole canvas. Measured on the sun sky's 256^2 bake: mean 0.004,
# 99.9th percentile 0, max 12 (SwiftShader's filtering of the 8^2 level); a chain mirrored in
# x: mean 11.4, p99 125.
ROW_MEAN_TOLERANCE = 0.25
ROW_P999_TOLERANCE = 4
# the floor: half-float LTC tables in the page, float32 in Python
FLOOR_MEAN_TOLERANCE = 0.5
FLOOR_P999_TOLERANCE = 8
WIDTH = 768
READY = "window.envbakeViewer && (window.envbakeViewer.ready || window.envbakeViewer.error)"


@pytest.fixture(scope="module")
def sky_bake(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sky") / "sky"
    assert invoke("bake", f"{DATA}/sky_sun.hdr", "-o", folder, "-q").exit_code == 0
    return folder


def _srgb8(linear):
    return np.round(tonemap(linear) * 255).astype(np.int16)


def _compare(want, got, folder, name):
    """(mean, 99.9th percentile) of |want - got| in 8-bit levels; the three pictures and the
    difference x 10 are saved as name_*.png for a failure."""
    from envbake.io.images import write_image
    diff = np.abs(want.astype(np.int16) - got.astype(np.int16))
    for suffix, img in (("want", want), ("got", got), ("diff", np.clip(diff * 10, 0, 255))):
        write_image(os.path.join(folder, f"{name}_{suffix}.png"), img.astype(np.float32) / 255, "uint8")
    return float(diff.mean()), float(np.percentile(diff, 99.9))


def _open(page, steps, folder):
    report = drive(page, [{"wait": READY}, {"eval": "window.envbakeViewer.error"}] + steps, folder)
    assert "failure" not in report, report["failure"]
    assert report["results"][1] is None, report["results"][1]
    return report


@pytest.fixture(scope="module")
def session(sky_bake, ltc64, tmp_path_factory):
    """The page of the sun sky's bake with LTC tables, driven once: the row scene at fixed
    camera and exposure, a slider moved, a key pressed, a drag, and the floor."""
    folder = tmp_path_factory.mktemp("view")
    page = folder / "sky_view.html"
    write_view(page, load_bake(sky_bake), ltc64)
    draw = {"eval": "window.envbakeViewer.set({})"}
    canvas = {"canvas": "#view"}
    steps, shots = [], {}

    def shot(name, *before):
        steps.extend(before)
        steps.append(canvas)
        shots[name] = len(steps) + 1          # _open puts two steps first
    shot("row", {"eval": f"window.envbakeViewer.set({{width: {WIDTH}}})"})
    shot("row multitap", {"eval": "window.envbakeViewer.set({lookup: 'multitap'})"})
    shot("brighter", {"eval": "window.envbakeViewer.set({lookup: 'split-sum'})"}, _slider("exposure", 1.5))
    shot("sphere", {"key": "r"}, {"eval": f"window.envbakeViewer.set({{width: {WIDTH}}})"},
         {"key": "2"}, draw)
    shot("metal", {"key": "m"}, draw)
    shot("smoother", *[{"key": "["}] * 8, draw)
    shot("turned", {"drag": ["#view", 300, 150, 420, 170]}, draw)
    shot("floor", {"eval": "window.envbakeViewer.set({mode: 'floor', yaw: 0, pitch: 0, roughness: 0.3, metalness: 0})"})
    shot("light moved", {"drag": ["#view", 384, 150, 250, 200]}, draw)
    steps.append({"eval": "JSON.stringify(window.envbakeViewer.state)"})
    state_at = len(steps) + 1
    steps.append({"screenshot": str(folder / "page.png")})
    report = _open(page, steps, folder)
    return {"report": report, "folder": folder, "page": page,
            "state": json.loads(report["results"][state_at]),
            "shots": {name: png_pixels(report["results"][i], folder / f"{name.replace(' ', '_')}.png")
                      for name, i in shots.items()}}


def _slider(name, value):
    """Move a slider as a user does: its value, then its input event."""
    return {"eval": f"(() => {{ const s = document.getElementById('{name}'); s.value = '{value}';"
                    f" s.dispatchEvent(new Event('input')); return window.envbakeViewer.set({{}}); }})()"}


def test_row_matches_preview(session, sky_bake):
    """The GPU's sphere grid against preview's CPU rendering of the same bake, same scene."""
    linear, _ = render_spheres(load_bake(sky_bake), WIDTH)
    got = session["shots"]["row"]
    assert got.shape == linear.shape
    mean, p999 = _compare(_srgb8(linear), got, session["folder"], "row")
    assert mean <= ROW_MEAN_TOLERANCE and p999 <= ROW_P999_TOLERANCE, (mean, p999, session["folder"])


def test_row_multitap_matches_preview(session, sky_bake):
    """The same grid read by envbakeSpecularMultitap (the 4-tap table in the page, as half
    floats) against preview's CPU rendering with --specular-method multitap."""
    linear, _ = render_spheres(load_bake(sky_bake), WIDTH, method="multitap", taps=4)
    mean, p999 = _compare(_srgb8(linear), session["shots"]["row multitap"], session["folder"],
                          "row_multitap")
    assert mean <= ROW_MEAN_TOLERANCE and p999 <= ROW_P999_TOLERANCE, (mean, p999, session["folder"])
    split = session["shots"]["row"].astype(int)
    assert np.abs(session["shots"]["row multitap"].astype(int) - split).mean() > 0.2   # it reads differently


def test_floor_matches_area_preview(session, ltc64):
    """The area light: envbake's GLSL polygonal-light functions with the tables in the page,
    against preview --area-light's LTC (one strip of roughness 0.3)."""
    linear, _, _ = area_render(ltc64, WIDTH, split=WIDTH, strips=(0.3,))
    got = session["shots"]["floor"]
    mean, p999 = _compare(_srgb8(linear), got, session["folder"], "floor")
    assert mean <= FLOOR_MEAN_TOLERANCE and p999 <= FLOOR_P999_TOLERANCE, (mean, p999, session["folder"])


def test_controls_change_the_picture(session):
    shots = session["shots"]
    def moved(a, b):
        return a.shape != b.shape or np.abs(a.astype(int) - b.astype(int)).mean() > 1.0
    for a, b, what in (("row", "brighter", "the exposure slider"), ("sphere", "metal", "the m key"),
                       ("metal", "smoother", "the [ key"), ("smoother", "turned", "dragging the view"),
                       ("floor", "light moved", "dragging the light")):
        assert moved(shots[a], shots[b]), what
    assert shots["brighter"].mean() > shots["row"].mean()
    state = session["state"]
    assert state["mode"] == "floor" and state["roughness"] == 0.3
    assert (state["lightX"], state["lightZ"]) != (0, -3.2)


def test_offline_and_quiet(session):
    """No console errors or warnings, no page errors, nothing fetched but the file itself."""
    report = session["report"]
    assert report["pageErrors"] == []
    bad = [m for m in report["console"] if m["type"] in ("error", "warning", "warn")]
    assert bad == [], bad
    assert set(report["requests"]) <= {session["page"].resolve().as_uri()}, report["requests"]


def test_mirrored_chain_fails_the_comparison(sky_bake, tmp_path):
    """The same test on a page whose chain is mirrored in x (SH and LUT intact) must fail."""
    mirrored = tmp_path / "mirrored"
    assert invoke("bake", f"{DATA}/sky_sun.hdr", "-o", mirrored, "--mirror", "x", "-q").exit_code == 0
    data = load_bake(sky_bake)
    data.specular = load_bake(mirrored).specular
    page = tmp_path / "broken.html"
    write_view(page, data)
    report = _open(page, [{"eval": f"window.envbakeViewer.set({{width: {WIDTH}}})"},
                          {"canvas": "#view"}], tmp_path)
    got = png_pixels(report["results"][3], tmp_path / "broken.png")
    linear, _ = render_spheres(load_bake(sky_bake), WIDTH)
    mean, p999 = _compare(_srgb8(linear), got, tmp_path, "broken")
    assert mean > 10 * ROW_MEAN_TOLERANCE and p999 > 10 * ROW_P999_TOLERANCE, (mean, p999)


# --------------------------------------------------------------------------- the file itself

def _payload(page):
    text = page.read_text()
    m = re.search(r'<script id="bake" type="application/json">(.*?)</script>', text, re.S)
    return text, json.loads(m.group(1))


def _halves(b64):
    return np.frombuffer(base64.b64decode(b64), "<f2").astype(np.float32)


def test_cli_writes_one_self_contained_file(sky_bake, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = invoke("view", sky_bake)
    assert r.exit_code == 0, r.output
    page = tmp_path / "sky_view.html"
    assert "wrote sky_view.html" in r.stderr
    text, payload = _payload(page)
    assert page.stat().st_size <= 8 * 1024 * 1024          # a 256^2, 6-level bake
    # every byte inside: no URL, no external script, style or image
    assert not re.search(r"https?:|<link|\bsrc\s*=|url\(|import\s*\(", text)
    # the chain is the bake's, in half floats
    data = load_bake(sky_bake)
    assert payload["chain"]["sizes"] == [lv.shape[1] for lv in data.specular]
    chain = _halves(payload["chain"]["data"])
    want = np.concatenate([lv[..., :3].ravel() for lv in data.specular])
    np.testing.assert_allclose(chain, np.minimum(want, 65504), rtol=1e-3, atol=1e-6)
    assert any("E/pi" in line for line in payload["caption"])
    assert any(line.startswith("frame: rotate 0 deg") for line in payload["caption"])
    assert "ltc" not in payload                              # this bake has no LTC tables


def test_size_lowers_the_chain(sky_bake, tmp_path):
    small = tmp_path / "small.html"
    assert invoke("view", sky_bake, "-o", small, "--size", 64).exit_code == 0
    _, payload = _payload(small)
    assert payload["chain"]["sizes"] == [64, 32, 16, 8, 4, 2]
    assert small.stat().st_size < 400 * 1024
    for size, words in ((16, "at least 32 texels"), (48, "not a power of two")):
        r = invoke("view", sky_bake, "-o", tmp_path / "x.html", "--size", size)
        assert r.exit_code == 2 and words in r.stderr, r.stderr
        assert not (tmp_path / "x.html").exists()


def test_environment_map_in_memory(tmp_path):
    """An image is baked in memory with the defaults; --rotate is named in the caption."""
    page = tmp_path / "d.html"
    r = invoke("view", f"{DATA}/direction.exr", "-o", page, "--rotate", "90", "--size", 32)
    assert r.exit_code == 0, r.output
    _, payload = _payload(page)
    assert payload["chain"]["sizes"][0] <= 32
    assert any(line.startswith("frame: rotate 90 deg") for line in payload["caption"])


@pytest.mark.parametrize("language", ["glsl", "hlsl"])
def test_specular_function_compiles_with_glslang(tmp_path, language):
    exe = executable("glslangValidator", "glslang-tools")
    src = invoke("lut", "--format", language).stdout
    if language == "glsl":
        src = "#version 430\n" + src + """
uniform samplerCube c; uniform sampler2D l; uniform sampler2D t; out vec4 o;
void main() { vec3 n = vec3(0,0,1), v = vec3(0,0.6,0.8), f0 = vec3(0.04);
  o = vec4(envbakeSpecular(c, l, 6.0, n, v, 0.5, f0) + envbakeSpecularDominant(c, l, 6.0, n, v, 0.5, f0)
           + envbakeSpecularMultitap(c, l, t, n, v, 0.5, f0), 1.0); }
"""
        path, args = tmp_path / "s.frag", []
    else:
        src += """
TextureCube c : register(t0); Texture2D l : register(t1); Texture2D t : register(t2);
SamplerState s : register(s0);
float4 main(float4 pos : SV_Position) : SV_Target {
  float3 n = float3(0,0,1), v = float3(0,0.6,0.8), f0 = float3(0.04,0.04,0.04);
  return float4(envbakeSpecular(c, l, s, 6.0, n, v, 0.5, f0) + envbakeSpecularDominant(c, l, s, 6.0, n, v, 0.5, f0)
                + envbakeSpecularMultitap(c, l, t, s, n, v, 0.5, f0), 1.0);
}
"""
        path, args = tmp_path / "s.hlsl", ["-V", "-D", "-e", "main", "-o", str(tmp_path / "s.spv")]
    path.write_text(src)
    r = subprocess.run([exe, *args, "-S", "frag", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
