"""envbake bake, the Python API, arrays, determinism and life in a pipeline."""
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import envbake
from envbake.io.dds import read_dds
from envbake.io.images import read_image

from conftest import DATA, REPO

SMALL = ["--size", "32", "--lut-size", "16", "--lut-samples", "256", "--irradiance-size", "8"]


def _exe():
    """The envbake script of the Python running the tests (its venv need not be on PATH)."""
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    return exe if os.path.exists(exe) else shutil.which("envbake")


def _envbake(*args, **kw):
    exe = _exe()
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, **kw)


def _digest(folder):
    return {p: hashlib.sha256((folder / p).read_bytes()).hexdigest() for p in sorted(os.listdir(folder))}


def test_bake_writes_everything_and_the_manifest_matches(run, tmp_path):
    out = tmp_path / "out"
    r = run("bake", f"{DATA}/sky_sun.hdr", "-o", out, *SMALL)
    assert r.exit_code == 0, r.stderr
    assert sorted(os.listdir(out)) == ["brdf_lut.dds", "irradiance.dds", "manifest.json", "sh.json",
                                       "specular.dds"]
    m = json.loads((out / "manifest.json").read_text())
    assert m["envbake"] == envbake.__version__
    src = m["sources"][0]
    assert src["path"] == f"{DATA}/sky_sun.hdr"
    assert src["sha256"] == hashlib.sha256(open(f"{DATA}/sky_sun.hdr", "rb").read()).hexdigest()
    outputs = {o["kind"]: o for o in m["outputs"]}
    spec = outputs["specular"]
    assert spec["file"] == "specular.dds" and spec["pixel_format"] == "rgba16f"
    assert [lv["roughness"] for lv in spec["levels"]] == [0, 0.5, 1.0]
    assert [lv["face_size"] for lv in spec["levels"]] == [32, 16, 8]
    d = read_dds(out / "specular.dds")
    assert d.format == "rgba16f" and len(d.levels) == 3 and d.width == 32
    irr = outputs["irradiance"]
    assert read_dds(out / "irradiance.dds").width == irr["face_size"] == 8
    lut = outputs["brdf_lut"]
    assert read_dds(out / lut["file"]).levels[0].shape == (1, 16, 16, 2) and lut["pixel_format"] == "rg16f"
    sh = json.loads((out / "sh.json").read_text())
    assert outputs["sh"]["coefficients"][0]["radiance"] == sh["radiance"]
    assert outputs["sh"]["window"] == sh["window"]
    assert "time" not in (out / "manifest.json").read_text().lower()


def test_bake_is_byte_identical_across_runs_and_thread_counts(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert _envbake("--threads", "1", "bake", f"{DATA}/sky_sun.hdr", "-o", a, *SMALL).returncode == 0
    assert _envbake("--threads", "2", "bake", f"{DATA}/sky_sun.hdr", "-o", b, *SMALL).returncode == 0
    assert _digest(a) == _digest(b)
    c = tmp_path / "c"
    assert _envbake("bake", f"{DATA}/sky_sun.hdr", "-o", c, "--container", "exr", *SMALL).returncode == 0
    d = tmp_path / "d"
    assert _envbake("--threads", "1", "bake", f"{DATA}/sky_sun.hdr", "-o", d, "--container", "exr",
                    *SMALL).returncode == 0
    assert _digest(c) == _digest(d)


def test_cube_map_array_equals_single_bakes(run, tmp_path):
    inputs = [f"{DATA}/sky_sun.hdr", f"{DATA}/direction.exr"]
    assert run("bake", *inputs, "-o", tmp_path / "arr", *SMALL, "--pixel-format", "rgba32f").exit_code == 0
    m = json.loads((tmp_path / "arr" / "manifest.json").read_text())
    assert m["array_order"] == inputs
    arr = read_dds(tmp_path / "arr" / "specular.dds")
    assert arr.array_size == 2
    for k, path in enumerate(inputs):
        single = tmp_path / f"s{k}"
        assert run("bake", path, "-o", single, *SMALL, "--pixel-format", "rgba32f").exit_code == 0
        one = read_dds(single / "specular.dds")
        for m_ in range(3):
            np.testing.assert_array_equal(arr.levels[m_][6 * k:6 * k + 6], one.levels[m_])
        irr = read_dds(tmp_path / "arr" / "irradiance.dds").levels[0][6 * k:6 * k + 6]
        np.testing.assert_array_equal(irr, read_dds(single / "irradiance.dds").levels[0])
    # EXR: one multi-part file, a whole cube env map per part
    assert run("bake", *inputs, "-o", tmp_path / "arr_exr", *SMALL, "--container", "exr",
               "--pixel-format", "rgba32f").exit_code == 0
    img = read_image(tmp_path / "arr_exr" / "specular.exr", all_levels=True)
    assert len(img.mips) == 2 and img.cube_env and img.attributes["envbake:levels"] == 3
    for k, path in enumerate(inputs):
        assert [lv.shape[:2] for lv in img.mips[k]][:3] == [(192, 32), (96, 16), (48, 8)]
        single = tmp_path / f"e{k}"
        assert run("bake", path, "-o", single, *SMALL, "--container", "exr",
                   "--pixel-format", "rgba32f").exit_code == 0
        one = read_image(single / "specular.exr", all_levels=True)
        for m_ in range(len(one.mips[0])):
            np.testing.assert_array_equal(img.mips[k][m_], one.mips[0][m_])


def test_python_api(tmp_path):
    env = envbake.load_environment(f"{DATA}/direction.exr")
    c = envbake.sh(env)
    assert c.radiance.shape == (9, 3)
    assert envbake.irradiance(env, size=8).shape == (6, 8, 8, 3)
    chain = envbake.prefilter(env, size=16, levels=3)
    assert [lv.shape[1] for lv in chain] == [16, 8, 4]
    assert envbake.brdf_lut(size=8, samples=64).shape == (8, 8, 2)
    m = envbake.bake(f"{DATA}/direction.exr", tmp_path / "api", size=16, lut_size=8, lut_samples=64)
    assert (tmp_path / "api" / "manifest.json").exists() and m["outputs"][2]["face_size"] == 16


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_bake_leaves_nothing(tmp_path, sig):
    out = tmp_path / "out"
    src = tmp_path / "big.exr"
    sys.path.insert(0, DATA)
    from generate import sky_sun_latlong
    from envbake.io.images import write_image
    write_image(src, sky_sun_latlong(2048), "float")
    exe = _exe()
    p = subprocess.Popen([exe, "bake", str(src), "-o", str(out), "--size", "512", "--lut-samples", "65536"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(2.0)
    start = time.time()
    p.send_signal(sig)
    _, err = p.communicate(timeout=30)
    assert time.time() - start < 5
    assert p.returncode != 0 and "interrupted" in err
    left = os.listdir(out) if out.exists() else []
    assert "manifest.json" not in left and not [f for f in left if f.startswith(".")]


def test_makefile_example_builds_once(tmp_path):
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    work = tmp_path / "repo"
    (work / "examples").mkdir(parents=True)
    shutil.copy(os.path.join(REPO, "examples", "Makefile"), work / "examples" / "Makefile")
    shutil.copytree(DATA, work / "data_synthetic")
    flags = ["ENVBAKE_FLAGS=--size 16 --lut-size 8 --lut-samples 64 --irradiance-size 4",
             f"ENVBAKE={_exe()}"]
    r = subprocess.run(["make", "-j2", *flags], cwd=work / "examples", capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    names = sorted(os.path.splitext(f)[0] for f in os.listdir(work / "data_synthetic")
                   if f.endswith((".exr", ".hdr")))
    assert sorted(os.listdir(work / "examples" / "out")) == names
    r = subprocess.run(["make", "-j2", *flags], cwd=work / "examples", capture_output=True, text=True)
    assert "envbake" not in r.stdout                     # nothing to do the second time
    time.sleep(1.1)
    os.utime(work / "data_synthetic" / "constant.exr")
    r = subprocess.run(["make", "-j2", *flags], cwd=work / "examples", capture_output=True, text=True)
    assert r.stdout.count(" --threads 1 bake") == 1 and "constant.exr" in r.stdout


def test_concurrent_cold_starts_share_a_valid_numba_cache(tmp_path):
    """Two bakes starting at once with an empty numba cache both compile and write it; a third
    run loads it. All three agree byte for byte."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    args = [f"{DATA}/direction.exr", *SMALL]
    procs = [subprocess.Popen([_exe(), "bake", *args, "-o", str(tmp_path / f"o{k}")], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for k in range(2)]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    r = subprocess.run([_exe(), "bake", *args, "-o", str(tmp_path / "o2")], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert _digest(tmp_path / "o0") == _digest(tmp_path / "o1") == _digest(tmp_path / "o2")
    assert any(f.endswith(".nbi") for _, _, fs in os.walk(tmp_path / "numba-cache") for f in fs)


def test_benchmarks_run_as_installed_from_the_checkout(tmp_path):
    """`python benchmarks/run.py` from the repository root with envbake installed (not
    editable): the checkout's envbake/ must not shadow the installed package."""
    out = tmp_path / "results.md"
    r = subprocess.run([sys.executable, os.path.join(REPO, "benchmarks", "run.py"), "--smoke",
                        "--output", str(out)], capture_output=True, text=True, cwd=REPO,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    text = out.read_text()
    assert "| prefilter 256/6 64x32 |" in text and text.count("accuracy") == 1
    mean_errors = [float(x) for x in text.split("accuracy ")[1].split("\n")[0].split()]
    assert len(mean_errors) == 3 and all(0 <= e < 0.1 for e in mean_errors)     # levels 0-2
    chain = [float(x) for x in text.split("\nchain ")[1].split("\n")[0].split()]
    assert len(chain) == 6 and all(0 <= e < 0.05 for e in chain), chain   # the specular table's path
    assert "| multitap K=4 | 9 |" in text and "**Never worse than dominant**" in text   # lookups


def test_bake_is_byte_identical_wherever_the_checkout_lives(tmp_path):
    """The same relative input baked in two different directories gives the same bytes: no
    absolute path, time or location ends up in any file."""
    digests = []
    for where in ("a", "deeper/b/c"):
        root = tmp_path / where
        (root / "data").mkdir(parents=True)
        shutil.copy(f"{DATA}/sky_sun.hdr", root / "data" / "sky.hdr")
        for fmt in ("dds", "exr"):
            r = _envbake("bake", "data/sky.hdr", "-o", f"out_{fmt}", "--container", fmt, *SMALL, cwd=root)
            assert r.returncode == 0, r.stderr
        digests.append({fmt: _digest(root / f"out_{fmt}") for fmt in ("dds", "exr")})
    assert digests[0] == digests[1]
    assert str(tmp_path) not in (tmp_path / "a" / "out_dds" / "manifest.json").read_text()
