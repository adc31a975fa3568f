"""The viewer's "Area light" scene with every shape, in a real browser (headless Chromium,
WebGL2 on SwiftShader; one page load): each render against `preview --area-light`'s CPU
rendering (the LTC half) of the same light, the `t` key and the shape menu change the
picture, and the page stays quiet and offline."""
import numpy as np
import pytest

from envbake.render.area_preview import LIGHTS, SceneLight, render
from envbake.render.preview import load_bake
from envbake.render.viewer import write_view

from browser_client import drive, png_pixels
from test_view import READY, WIDTH, _compare, _srgb8, sky_bake  # noqa: F401 - the fixture

# 8-bit levels over the canvas: half-float tables and chain in the page, float32 in Python;
# SwiftShader's trilinear filtering of the chain for the textured quad
MEAN_TOLERANCE = {"textured": 1.0}
P999_TOLERANCE = {"textured": 12}


@pytest.fixture(scope="module")
def shapes_session(sky_bake, ltc64, tmp_path_factory):
    folder = tmp_path_factory.mktemp("shapes")
    page = folder / "shapes_view.html"
    write_view(page, load_bake(sky_bake), ltc64, size=32)
    steps = [{"eval": f"window.envbakeViewer.set({{width: {WIDTH}}})"}]
    shots = {}
    for kind in LIGHTS:
        steps.append({"eval": "window.envbakeViewer.set({mode: 'floor', yaw: 0, pitch: 0, "
                              f"roughness: 0.3, metalness: 0, light: '{kind}'}})"})
        steps.append({"canvas": "#view"})
        shots[kind] = len(steps) + 1
    steps += [{"key": "t"}, {"eval": "window.envbakeViewer.set({})"}, {"canvas": "#view"}]
    shots["after t"] = len(steps) + 1
    steps.append({"eval": "JSON.stringify(window.envbakeViewer.state)"})
    state_at = len(steps) + 1
    steps.append({"eval": "(() => { const s = document.getElementById('lightShape'); s.value = 'disk';"
                          " s.dispatchEvent(new Event('change')); window.envbakeViewer.set({});"
                          " return window.envbakeViewer.state.light; })()"})
    menu_at = len(steps) + 1
    report = drive(page, [{"wait": READY}, {"eval": "window.envbakeViewer.error"}] + steps, folder)
    assert "failure" not in report, report["failure"]
    assert report["results"][1] is None, report["results"][1]
    return {"report": report, "folder": folder, "page": page,
            "state": report["results"][state_at], "menu": report["results"][menu_at],
            "shots": {name: png_pixels(report["results"][i], folder / f"{name.replace(' ', '_')}.png")
                      for name, i in shots.items()}}


@pytest.mark.parametrize("kind", LIGHTS)
def test_every_shape_matches_the_area_preview(shapes_session, ltc64, kind):
    """envbake's GLSL for the shape, with the tables (and the test texture's chain) in the page,
    against preview --area-light's LTC for the same light (one strip of roughness 0.3)."""
    linear, _, _ = render(ltc64, WIDTH, split=WIDTH, strips=(0.3,), light=SceneLight(kind))
    got = shapes_session["shots"][kind]
    mean, p999 = _compare(_srgb8(linear), got, shapes_session["folder"], f"shape_{kind}")
    print(f"{kind}: mean {mean:.3f}, 99.9th percentile {p999:.1f} (8-bit levels)")
    assert mean <= MEAN_TOLERANCE.get(kind, 0.5) and p999 <= P999_TOLERANCE.get(kind, 8), \
        (kind, mean, p999, shapes_session["folder"])


def test_the_shapes_differ_and_the_controls_choose_them(shapes_session):
    shots = shapes_session["shots"]
    for a, b in zip(LIGHTS, LIGHTS[1:]):
        assert np.abs(shots[a].astype(int) - shots[b].astype(int)).mean() > 0.5, (a, b)
    assert np.array_equal(shots["after t"], shots["quad"])      # t cycles tube -> quad
    assert '"light":"quad"' in shapes_session["state"] and shapes_session["menu"] == "disk"
    report = shapes_session["report"]
    assert report["pageErrors"] == []
    assert [m for m in report["console"] if m["type"] in ("error", "warning", "warn")] == []
    assert set(report["requests"]) <= {shapes_session["page"].resolve().as_uri()}
