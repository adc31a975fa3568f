"""`envbake view --gpu-filter`: the page carries level 0 only and makes the chain at load with
`envbake fastfilter`'s WebGL2 passes (headless chromium, SwiftShader). Its spheres agree with the
full page's (the CPU's accurate chain); the same page with a transposed tap table does not."""
import base64

import numpy as np
import pytest

from browser_client import drive, png_pixels
from conftest import DATA, invoke
from envbake.lighting import fastfilter
from fastfilter_cases import transposed

READY = "window.envbakeViewer && (window.envbakeViewer.ready || window.envbakeViewer.error)"
WIDTH = 768
# 8-bit sRGB levels over the canvas, --gpu-filter's page against the full page. Measured on
# the sun sky: mean 0.035, 99.9th percentile 1, max 2.
MEAN, P999 = 0.25, 4


def _render(page, folder):
    report = drive(page, [{"wait": READY}, {"eval": "window.envbakeViewer.error"},
                          {"eval": f"window.envbakeViewer.set({{width: {WIDTH}}})"}, {"canvas": "#view"},
                          {"eval": "window.envbakeViewer.gpuFilterMilliseconds || null"},
                          {"screenshot": str(page) + ".png"}], str(folder))
    assert "failure" not in report, report["failure"]
    assert report["results"][1] is None, report["results"][1]
    assert report["pageErrors"] == [], report["pageErrors"]
    assert [m for m in report["console"] if m["type"] in ("error", "warning")] == []
    return png_pixels(report["results"][3], str(page) + "_canvas.png").astype(int), report["results"][4]


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gpu_view")
    assert invoke("bake", f"{DATA}/sky_sun.hdr", "-o", folder / "sky", "-q").exit_code == 0
    assert invoke("view", folder / "sky", "-o", folder / "full.html").exit_code == 0
    r = invoke("view", folder / "sky", "-o", folder / "gpu.html", "--gpu-filter")
    assert r.exit_code == 0, r.stderr
    text = (folder / "gpu.html").read_text()
    words = lambda tables: base64.b64encode(np.ascontiguousarray(           # noqa: E731
        fastfilter.table_texture(tables)[0], "<u4").tobytes()).decode("ascii")
    shipped = words(fastfilter.load_tables())
    assert text.count(shipped) == 1
    (folder / "wrong.html").write_text(text.replace(shipped, words(transposed(fastfilter.load_tables()))))
    return folder, {name: _render(folder / f"{name}.html", folder) for name in ("full", "gpu", "wrong")}


def test_the_gpu_filtered_page_matches_the_full_page(pages):
    folder, shots = pages
    (full, none), (gpu, milliseconds) = shots["full"], shots["gpu"]
    assert none is None and milliseconds > 0             # the full page filters nothing
    diff = np.abs(full - gpu)
    assert diff.mean() <= MEAN and np.percentile(diff, 99.9) <= P999, (diff.mean(), folder)
    assert gpu.mean() > 20                                # the spheres are lit


def test_a_transposed_table_fails(pages):
    folder, shots = pages
    diff = np.abs(shots["full"][0] - shots["wrong"][0])
    assert diff.mean() > 4 * MEAN, (diff.mean(), folder)


def test_the_page_holds_level_0_only(pages, tmp_path):
    folder, _ = pages
    import json
    import re
    text = (folder / "gpu.html").read_text()
    payload = json.loads(re.search(r'<script id="bake" type="application/json">(.*?)</script>', text, re.S).group(1))
    assert payload["chain"]["sizes"] == [256, 128, 64, 32, 16, 8]
    assert len(base64.b64decode(payload["chain"]["data"])) == 6 * 256 * 256 * 3 * 2
    r = invoke("view", folder / "sky", "-o", tmp_path / "x.html", "--gpu-filter", "--size", "128")
    assert r.exit_code == 2 and "--gpu-filter has taps" in r.stderr, r.stderr
    assert not (tmp_path / "x.html").exists()
