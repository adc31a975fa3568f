"""Mutation fuzzing of every reader: a corrupted file gives a clean result or an InputError
(exit 2 with one line), never another exception, a numpy warning or stray output."""
import os
import shutil
import subprocess
import sys
import warnings

import numpy as np
import pytest

from envbake.errors import InputError
from envbake.pipeline.inputs import load_environment
from envbake.pipeline.inspect import inspect_file
from envbake.pipeline.jobs import SHCoefficients
from envbake.render.preview import load_bake

from fuzz_corpus import mutants, write_corpus

MUTANTS_PER_KIND = 40


def _readers(kind):
    if kind == "sh-json":
        return [SHCoefficients.from_json]
    if kind == "manifest":
        return [load_bake]
    return [load_environment, inspect_file]


def _try(reader, path):
    """'ok' or 'input', or the unexpected exception / warning as text."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            reader(path)
            return "ok"
        except InputError as exc:
            assert "\n" not in str(exc), str(exc)
            return "input"
        except Exception as exc:     # noqa: BLE001 - what the test is looking for
            return f"{reader.__name__}({os.path.basename(path)}): {type(exc).__name__}: {exc}"


def _mutant_paths(files, kind, target, data):
    """Where a mutant of `kind` goes, and the path the reader is given."""
    if kind == "faces":
        folder = os.path.dirname(files["faces"])
        for short in ("px", "nx", "py", "ny", "pz", "nz"):
            shutil.copy(os.path.join(folder, f"sky_{short}.exr"), os.path.join(target, f"sky_{short}.exr"))
        victim = os.path.join(target, "sky_py.exr")
        return victim, os.path.join(target, "sky_{face}.exr")
    if kind == "manifest":
        folder = os.path.dirname(files["manifest"])
        for name in os.listdir(folder):
            shutil.copy(os.path.join(folder, name), os.path.join(target, name))
        return os.path.join(target, "manifest.json"), os.path.join(target, "manifest.json")
    name = os.path.join(target, os.path.basename(files[kind]))
    return name, name


def test_mutants_of_every_readable_kind(tmp_path, run):
    files = write_corpus(str(tmp_path / "corpus"), run)
    rng = np.random.default_rng(20261214)
    problems, outcomes = [], {"ok": 0, "input": 0}
    for kind, source in sorted(files.items()):
        victim_source = os.path.join(os.path.dirname(source), "sky_py.exr") if kind == "faces" else source
        data = open(victim_source, "rb").read()
        for k, mutant in enumerate(mutants(data, rng, MUTANTS_PER_KIND)):
            target = tmp_path / f"{kind}-{k}"
            target.mkdir()
            victim, path = _mutant_paths(files, kind, str(target), data)
            with open(victim, "wb") as f:
                f.write(mutant)
            for reader in _readers(kind):
                result = _try(reader, path)
                if result in outcomes:
                    outcomes[result] += 1
                else:
                    problems.append(result)
    assert not problems, problems[:10]
    assert outcomes["input"] > 100 and outcomes["ok"] > 50, outcomes   # both outcomes happen


def _exe():
    exe = os.path.join(os.path.dirname(sys.executable), "envbake")
    return exe if os.path.exists(exe) else shutil.which("envbake")


def test_mutants_through_the_command_line(tmp_path, run):
    """A handful through the whole program: exit 0, or exit 2 with exactly one stderr line and
    nothing from the C libraries (libpng prints its complaints by itself)."""
    files = write_corpus(str(tmp_path / "corpus"))
    rng = np.random.default_rng(7)
    checked = 0
    for kind in ("png", "exr", "hdr", "dds-rgba16f"):
        data = open(files[kind], "rb").read()
        for k, mutant in enumerate(mutants(data, rng, 12)):
            path = tmp_path / f"m{k}{os.path.splitext(files[kind])[1]}"
            path.write_bytes(mutant)
            r = subprocess.run([_exe(), "prefilter", str(path), "-o", str(tmp_path / "o.dds"),
                                "--size", "8"], capture_output=True, text=True)
            lines = r.stderr.strip().splitlines()
            if r.returncode == 2:
                checked += 1
                assert len(lines) == 1 and lines[0].startswith("envbake: error: "), r.stderr
                assert str(path) in lines[0]
            else:
                assert r.returncode == 0, r.stderr
                assert all(line.startswith("envbake: warning: ") for line in lines), r.stderr
            if checked >= 2 and k >= 3:
                break
    assert checked >= 4


@pytest.mark.parametrize("header", ["dds", "hdr"])
def test_huge_claimed_dimensions_are_refused_before_allocating(tmp_path, header):
    if header == "dds":
        data = bytearray(dds_bytes())
        data[12:16] = (65536).to_bytes(4, "little")      # height
        data[16:20] = (65536).to_bytes(4, "little")      # width
        path = tmp_path / "huge.dds"
    else:
        data = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 65536 +X 65536\n" + bytes(64)
        path = tmp_path / "huge.hdr"
    path.write_bytes(bytes(data))
    with pytest.raises(InputError, match="65536x65536"):
        load_environment(path)


def dds_bytes():
    from envbake.io import dds
    return dds.encode_dds([np.ones((1, 4, 8, 4), np.float32)], "rgba16f")
