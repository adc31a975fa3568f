"""The runtime probe filter on a real GPU API: `envbake fastfilter --format js`'s WebGL2 passes
run in headless Debian chromium (SwiftShader, float render targets; tests/browser/fastfilter.html
served on 127.0.0.1, one page load) on the sun sky and two photographed HDRIs. Every level read
back equals the CPU twin (`--method fast`) within half-float rounding and is within issue 31's
2% of the definition (tests/naive.py); the same passes with a transposed table fail."""
import base64
import json
import os
import shutil

import numpy as np
import pytest

import envbake
from browser_client import assert_clean, drive, serve
from conftest import invoke
from envbake.lighting import fastfilter
from fastfilter_cases import BOUND, input_path, level_errors, transposed

HERE = os.path.dirname(os.path.abspath(__file__))
INPUTS = ["sun", "studio", "lobby"]
WRONG = "studio"              # also run with a transposed table
# |GPU - CPU| per texel within half-float rounding (2^-11 relative: half an ulp) of the CPU
# twin's value, or of 1e-4 x the level's mean where the texel is darker. Measured: <= 7.1e-6
# (float32 sums in another order).
HALF = 2.0 ** -11


@pytest.fixture(scope="module")
def gpu(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fastfilter_gpu")
    r = invoke("fastfilter", "--format", "js", "-o", folder)
    assert r.exit_code == 0, r.stderr
    shutil.copy(os.path.join(HERE, "browser", "fastfilter.html"), folder / "index.html")
    cpu, paths, runs = {}, {}, []
    for name in INPUTS:
        paths[name] = input_path(tmp_path_factory, name)
        cpu[name] = envbake.prefilter(envbake.load_environment(paths[name]), method="fast")
        rgba = np.concatenate([cpu[name][0], np.ones(cpu[name][0].shape[:3] + (1,), np.float32)], -1)
        (folder / f"{name}.bin").write_bytes(np.ascontiguousarray(rgba, "<f4").tobytes())
        runs.append({"name": name, "level0": f"{name}.bin", "taps": ""})
    words = fastfilter.table_texture(transposed(fastfilter.load_tables()))[0]
    (folder / "transposed.bin").write_bytes(np.ascontiguousarray(words, "<u4").tobytes())
    runs.append({"name": "transposed", "level0": f"{WRONG}.bin", "taps": "transposed.bin"})
    (folder / "inputs.json").write_text(json.dumps({"runs": runs}))
    with serve(folder) as base:
        report = drive(f"{base}index.html", [
            {"wait": "window.ffReady === true || !!window.ffError"}, {"eval": "window.ffError || null"},
            {"eval": "JSON.stringify({out: window.ffOut, renderer: window.ffRenderer})"},
            {"screenshot": str(folder / "page.png")}], str(folder), timeout=600)
        assert_clean(report, base, f"fast filter page (screenshot {folder / 'page.png'})")
    result = json.loads(report["results"][2])
    levels = {}
    for name, run in result["out"].items():
        chain = [None]
        for level, text in enumerate(run["levels"], start=1):
            n = 256 >> level
            chain.append(np.frombuffer(base64.b64decode(text), "<f4").reshape(6, n, n, 4)[..., :3])
        levels[name] = chain
    return levels, cpu, paths, folder, result


def test_the_page_filtered_every_run(gpu):
    levels, _, _, folder, result = gpu
    assert set(levels) == set(INPUTS) | {"transposed"}, folder
    assert "SwiftShader" in result["renderer"], result["renderer"]
    print({name: round(run["milliseconds"]) for name, run in result["out"].items()})


@pytest.mark.parametrize("name", INPUTS)
def test_the_gpu_equals_the_cpu_twin_within_half_float_rounding(gpu, name):
    levels, cpu, _, folder, _ = gpu
    for level in range(1, 6):
        g, c = levels[name][level].astype(np.float64), cpu[name][level].astype(np.float64)
        floor = 1e-4 * c.mean()
        worst = float((np.abs(g - c) / np.maximum(np.abs(c), floor)).max())
        print(f"{name} level {level}: |GPU - CPU| at most {worst:.2e} of the CPU's value")
        assert worst <= HALF, (name, level, worst, str(folder / "page.png"))


@pytest.mark.parametrize("name", INPUTS)
def test_the_gpu_levels_are_within_two_percent_of_the_definition(gpu, name):
    levels, _, paths, folder, _ = gpu
    errors = level_errors(paths[name], levels[name])
    print(name, "GPU against naive.py:", [f"{e:.2%}" for e in errors])
    assert max(errors) <= BOUND, (name, [f"{e:.2%}" for e in errors], str(folder / "page.png"))


def test_the_gpu_with_a_transposed_table_fails(gpu):
    levels, _, paths, folder, _ = gpu
    errors = level_errors(paths[WRONG], levels["transposed"])
    print("transposed table on the GPU:", [f"{e:.2%}" for e in errors])
    assert max(errors) > 2 * BOUND, folder
