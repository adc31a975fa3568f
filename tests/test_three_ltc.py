"""envbake's LTC tables in three.js, as a three.js user would drop them in: `envbake ltc
--format js` (RectAreaLightTexturesLib's layout and an install function), three.js's own
RectAreaLight and MeshStandardMaterial rendering a floor in headless Chromium, served on
127.0.0.1. The picture must match three.js's built-in tables (Heitz's fit of the same BRDF),
and a transposed table must not."""
import os
import shutil

import numpy as np
import pytest

from envbake._version import __version__
from envbake.io.js_module import encode_ltc_module

from browser_client import drive, png_pixels, serve
from clients import node_package
from conftest import invoke

HERE = os.path.dirname(os.path.abspath(__file__))
THREE = "three"               # .ci/run installs three@0.170.0
ROUGHNESS = (0.25, 0.5, 0.8)
# mean |ours - built-in| over the lit floor, in 8-bit levels, per roughness. Measured: see README.
TOLERANCE = 1.5


@pytest.fixture(scope="module")
def served(tmp_path_factory, ltc64):
    folder = tmp_path_factory.mktemp("three")
    shutil.copy(os.path.join(HERE, "browser", "three_ltc.html"), folder / "index.html")
    (folder / "ltc.js").write_text(encode_ltc_module(ltc64, __version__))
    os.symlink(node_package(THREE), folder / "three")
    with serve(folder) as base:
        yield folder, base + "index.html"


@pytest.fixture(scope="module")
def pictures(served):
    folder, url = served
    shots = {}
    for tables in ("builtin", "envbake", "transposed"):
        steps = [{"wait": "window.threeReady === true"}]
        steps += [{"eval": f"window.render({r})"} for r in ROUGHNESS]
        report = drive(f"{url}?tables={tables}", steps, str(folder))
        assert "failure" not in report, report["failure"]
        assert report["pageErrors"] == [], report["pageErrors"]
        assert [m for m in report["console"] if m["type"] == "error"] == [], report["console"]
        for i, r in enumerate(ROUGHNESS):
            shots[(tables, r)] = png_pixels(report["results"][1 + i], folder / f"{tables}_{r}.png")
    return shots, folder


def _difference(a, b):
    lit = (a.astype(int).sum(axis=2) > 6) | (b.astype(int).sum(axis=2) > 6)
    return float(np.abs(a.astype(int) - b.astype(int))[lit].mean())


@pytest.mark.parametrize("roughness", ROUGHNESS)
def test_envbake_tables_render_like_three_builtin(pictures, roughness):
    shots, folder = pictures
    ours = _difference(shots[("envbake", roughness)], shots[("builtin", roughness)])
    wrong = _difference(shots[("transposed", roughness)], shots[("builtin", roughness)])
    assert ours <= TOLERANCE, (ours, folder)
    assert wrong > 4 * max(ours, TOLERANCE / 4), (ours, wrong, folder)
    assert shots[("builtin", roughness)].mean() > 5                 # the light reaches the floor


def test_cli_writes_the_module(tmp_path):
    r = invoke("ltc", "--format", "js", "-o", tmp_path / "t.js", "--size", 8)
    assert r.exit_code == 0
    text = (tmp_path / "t.js").read_text()
    assert "export const SIZE = 8;" in text and "export function installEnvbakeLtc(THREE)" in text
    assert text.count("new Float32Array([") == 2 and "from './t.js'" in text
