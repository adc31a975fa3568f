"""`--method fast`, the runtime probe filter's CPU twin (lighting/fastfilter.py), against the
definition summed directly (tests/naive.py, which shares none of its code): every level >= 1
within issue 31's 2% mean on the bundled sun sky and on photographed HDRIs; a transposed table
fails. The CLI wiring, its refusals, and `envbake fastfilter`'s shaders compiled by
glslangValidator (a compiler we did not write)."""
import json
import os
import subprocess

import numpy as np
import pytest

import envbake
import naive
from clients import executable
from conftest import invoke
from envbake.io.dds import read_dds
from envbake.lighting import fastfilter
from envbake.lighting.fastfilter_shaders import HLSL_ENTRY
from fastfilter_cases import BOUND, SUN, input_path, level_errors, mean_error, transposed

INPUTS = ["sun", "studio", "lobby", "forest"]
LEVEL0_BOUND = 0.001    # level 0 is the area average (to_cube), as accurate's (SPEC: within 0.1%)


@pytest.fixture(scope="module")
def chains(tmp_path_factory):
    out = {}
    for name in INPUTS:
        path = input_path(tmp_path_factory, name)
        out[name] = path, envbake.prefilter(envbake.load_environment(path), method="fast")
    return out


@pytest.mark.parametrize("name", INPUTS)
def test_every_level_is_within_two_percent_of_the_definition(chains, name):
    path, chain = chains[name]
    assert [c.shape for c in chain] == [(6, 256 >> i, 256 >> i, 3) for i in range(6)]
    assert all(np.isfinite(c).all() and (c >= 0).all() for c in chain)
    errors = level_errors(path, chain)
    print(name, "CPU twin against naive.py:", [f"{e:.2%}" for e in errors])
    assert max(errors) <= BOUND, (name, [f"{e:.2%}" for e in errors])


@pytest.mark.parametrize("name", ["sun", "studio"])
def test_level0_is_the_area_average(chains, name):
    """Level 0 is SPEC's area average, as --method accurate's (main's to_cube computes it
    faster than one bilinear lookup a texel would)."""
    path, chain = chains[name]
    img = envbake.load_environment(path).pixels.astype(np.float64)
    index = np.random.default_rng(1).choice(6 * 256 * 256, 1000, replace=False)
    reference = naive.area_average(img, 256, index)[0]
    error = mean_error(chain[0].reshape(-1, 3)[index], reference)
    print(name, f"level 0 against the area average: {error:.2%}")
    assert error <= LEVEL0_BOUND


def test_a_transposed_table_fails(chains):
    path, chain = chains["studio"]
    level0 = chain[0]
    weights = np.array([0.2126390059, 0.7151686788, 0.0721923154])
    wrong = fastfilter.fast_chain(level0, weights, tables=transposed(fastfilter.load_tables()))
    errors = level_errors(path, wrong)
    print("transposed table:", [f"{e:.2%}" for e in errors])
    assert max(errors) > 2 * BOUND
    assert all(np.array_equal(a, b) for a, b in zip(chain, fastfilter.fast_chain(level0, weights)))


def test_the_cpu_twin_is_the_same_for_any_thread_count(chains):
    import numba
    level0 = chains["sun"][1][0]
    weights = np.array([0.2126390059, 0.7151686788, 0.0721923154])
    one = fastfilter.fast_chain(level0, weights)
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        other = fastfilter.fast_chain(level0, weights)
    finally:
        numba.set_num_threads(before)
    assert all(np.array_equal(a, b) for a, b in zip(one, other))


def test_prefilter_and_bake_method_fast(tmp_path, chains):
    r = invoke("prefilter", SUN, "--method", "fast", "-o", tmp_path / "fast.dds", "-q")
    assert r.exit_code == 0, r.stderr
    r = invoke("bake", SUN, "--method", "fast", "-o", tmp_path / "bake", "-q")
    assert r.exit_code == 0, r.stderr
    manifest = json.loads((tmp_path / "bake" / "manifest.json").read_text())
    specular = [o for o in manifest["outputs"] if o["kind"] == "specular"][0]
    assert specular["method"] == "fast" and specular["samples"] is None
    alone, baked = read_dds(tmp_path / "fast.dds"), read_dds(tmp_path / "bake" / "specular.dds")
    chain = chains["sun"][1]
    assert len(alone.levels) == len(baked.levels) == len(chain)
    for a, b, c in zip(alone.levels, baked.levels, chain):
        assert np.array_equal(a, b)
        assert np.array_equal(np.asarray(a)[..., :3], c.astype(np.float16).astype(np.asarray(a).dtype))


@pytest.mark.parametrize("options, message", [
    (("--size", "128"), "--size 256 --levels 6"),
    (("--levels", "5"), "--size 256 --levels 6"),
    (("--samples", "64"), "--samples does not go with --method fast"),
    (("--lobe", "phong"), "--lobe phong does not go with --method fast"),
    (("-o", "{tmp}/x.exr"), "not OpenEXR's"),
])
def test_prefilter_fast_refuses_what_its_tables_do_not_hold(tmp_path, options, message):
    options = [str(o).format(tmp=tmp_path) for o in options]
    if "-o" not in options:
        options += ["-o", str(tmp_path / "x.dds")]
    r = invoke("prefilter", SUN, "--method", "fast", *options)
    assert r.exit_code == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("options", [("--levels", "7"), ("--container", "exr"), ("--target", "babylon")])
def test_bake_fast_refuses_before_writing(tmp_path, options):
    r = invoke("bake", SUN, "--method", "fast", "-o", tmp_path / "out", *options)
    assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "out").exists()


def test_fastfilter_writes_shaders_that_compile(tmp_path):
    glslang = executable("glslangValidator", "glslang-tools")
    for language in ("glsl", "glsl450", "hlsl", "js", "json"):
        r = invoke("fastfilter", "--format", language, "-o", tmp_path / language)
        assert r.exit_code == 0, r.stderr
    for language in ("glsl", "glsl450"):
        folder = tmp_path / language
        shaders = sorted(f for f in os.listdir(folder) if f.endswith((".vert", ".frag")))
        assert len(shaders) == 7
        for name in shaders:
            done = subprocess.run([glslang, str(folder / name)], capture_output=True, text=True)
            assert done.returncode == 0, (language, name, done.stdout)
    hlsl = tmp_path / "hlsl" / "fastfilter.hlsl"
    for stage, entry in [("frag", e) for e in HLSL_ENTRY.values()] + [("vert", "envbakeFastVertex")]:
        done = subprocess.run([glslang, "-V", "-D", "-S", stage, "-e", entry, "-o", str(tmp_path / "x.spv"),
                               str(hlsl)], capture_output=True, text=True)
        assert done.returncode == 0, (entry, done.stdout)
    data = json.loads((tmp_path / "glsl" / "fastfilter.json").read_text())
    words = np.frombuffer((tmp_path / "glsl" / "fastfilter_taps.bin").read_bytes(), "<u4")
    assert words.size == data["tableWidth"] * data["tableHeight"] * 4
    assert max(data["reads"]) <= fastfilter.READ_BUDGET and data["levels"] == 6
    everything = json.loads((tmp_path / "json" / "fastfilter.json").read_text())
    assert set(everything["shaders"]) == {"vertex", "pyramid", "reduce", "threshold", "pack", "residual", "filter"}
