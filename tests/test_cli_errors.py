"""Bad input: one line on stderr naming the file, the problem and the fix; exit 2; no
traceback; an existing output left untouched."""
import os
import subprocess
import sys

import numpy as np
import pytest

from envbake.io.images import write_image


def _check_error(r, *needles, out=None, before=None):
    assert r.exit_code == 2, (r.exit_code, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("envbake: error: ")
    assert "Traceback" not in r.stderr
    for n in needles:
        assert n in lines[0], lines[0]
    if out is not None:
        assert out.read_bytes() == before
        assert [p for p in os.listdir(out.parent) if p.startswith(".")] == []


@pytest.fixture
def existing(tmp_path):
    out = tmp_path / "out.dds"
    out.write_bytes(b"previous contents")
    return out, out.read_bytes()


def test_missing_file(run, existing):
    r = run("convert", "nope.exr", "-o", existing[0])
    _check_error(r, "nope.exr", "no such file", out=existing[0], before=existing[1])


def test_not_an_image(run, tmp_path, existing):
    p = tmp_path / "notes.exr"
    p.write_text("this is not an image\n" * 20)
    _check_error(run("convert", p, "-o", existing[0]), "notes.exr", "not an image",
                 out=existing[0], before=existing[1])


def test_truncated_exr(run, tmp_path, existing):
    p = tmp_path / "t.exr"
    write_image(p, np.random.default_rng(0).uniform(0, 1, (128, 256, 3)).astype(np.float32), "float")
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    _check_error(run("convert", p, "-o", existing[0]), "t.exr", out=existing[0], before=existing[1])


def test_unknown_aspect_lists_supported(run, latlong_file, existing):
    p = latlong_file(np.ones((50, 70, 3), np.float32), "odd.exr")
    _check_error(run("convert", p, "-o", existing[0]), "odd.exr", "70x50", "4:3 horizontal cross",
                 "1:6 vertical strip", out=existing[0], before=existing[1])


def test_cross_with_unequal_sides(run, latlong_file, existing):
    p = latlong_file(np.ones((97, 128, 3), np.float32), "cross.exr")
    _check_error(run("convert", p, "-o", existing[0]), "cross.exr", "hcross", "not square",
                 out=existing[0], before=existing[1])


def test_nan_and_inf_texels_and_sanitize(run, latlong_file, existing):
    px = np.ones((32, 64, 3), np.float32)
    px[3, 4, 0] = np.nan
    px[5, 6, 1] = np.inf
    px[7, 8, 2] = -1
    p = latlong_file(px, "bad.exr")
    _check_error(run("convert", p, "-o", existing[0]), "bad.exr", "1 NaN", "1 Inf", "--sanitize",
                 out=existing[0], before=existing[1])
    r = run("convert", p, "-o", existing[0], "--sanitize", "--size", 8)
    assert r.exit_code == 0
    assert "replaced 1 NaN, 1 Inf and 1 negative" in r.stderr
    assert existing[0].read_bytes()[:4] == b"DDS "


def test_non_power_of_two_size(run, direction_latlong, existing):
    r = run("convert", direction_latlong, "-o", existing[0], "--size", 100)
    assert r.exit_code == 2 and "100 is not a power of two" in r.stderr
    assert existing[0].read_bytes() == existing[1]


def test_unsupported_dds_format(run, tmp_path, existing):
    from envbake.io import dds
    data = bytearray(dds.encode_dds([np.ones((6, 4, 4, 4), np.float32)], "rgba16f", cube=True))
    data[128:132] = (28).to_bytes(4, "little")
    p = tmp_path / "rgba8.dds"
    p.write_bytes(bytes(data))
    _check_error(run("convert", p, "-o", existing[0]), "rgba8.dds", "R8G8B8A8_UNORM",
                 out=existing[0], before=existing[1])


def test_traceback_only_with_verbose(tmp_path):
    env = dict(os.environ)
    base = [sys.executable, "-m", "envbake.cli.main"]
    r = subprocess.run(base + ["convert", str(tmp_path / "missing.exr"), "-o", str(tmp_path / "o.dds")],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    r = subprocess.run(base + ["-v", "convert", str(tmp_path / "missing.exr"), "-o", str(tmp_path / "o.dds")],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" in r.stderr
    assert not (tmp_path / "o.dds").exists()


def test_write_error_exits_1_with_one_line(run, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run("lut", "-o", blocker / "sub" / "lut.dds", "--size", 4, "--samples", 16)
    assert r.exit_code == 1, (r.exit_code, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "lut.dds" in lines[0] and "Traceback" not in r.stderr


def test_the_cli_cube_formats_are_the_library_s():
    from envbake.cli.options import CUBE_FORMATS
    from envbake.io.formats import CUBE_FORMATS as LIBRARY
    assert tuple(CUBE_FORMATS) == LIBRARY


def test_help_and_version_import_no_numba(tmp_path):
    code = ("import sys\nimport envbake.cli.main as m\n"
            "for args in (['--help'], ['--version'], ['bake', '--help'], ['prefilter', '--help']):\n"
            "    try:\n        m.cli.main(args, prog_name='envbake')\n    except SystemExit:\n        pass\n"
            "print('NUMBA' if 'numba' in sys.modules else 'NO-NUMBA')\n")
    # cwd away from the checkout: `python -c` puts the cwd first on sys.path, and the
    # checkout's envbake/ has no cli/ (that is mapped in by the installed package)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "NO-NUMBA"
    assert "$ envbake bake" in r.stdout and "$ envbake prefilter" in r.stdout


def test_an_interrupt_swallowed_in_a_ctypes_callback_is_not_reported_twice(tmp_path):
    """A signal landing in a callback from compiled code (numba's compiler) is 'unraisable':
    Python would print "Exception ignored in ..." before envbake's own line. The CLI's hook
    keeps quiet about our interruption and passes anything else on."""
    code = (
        "import ctypes, sys\n"
        "import envbake.cli.main as m\n"
        "try:\n    m.cli.main(['info', '--help'], prog_name='envbake')\nexcept SystemExit:\n    pass\n"
        "def raise_in_callback(exc):\n"
        "    @ctypes.CFUNCTYPE(None)\n"
        "    def callback():\n        raise exc\n"
        "    callback()\n"
        "print('HOOKED' if sys.unraisablehook is m._unraisable else 'NOT', file=sys.stderr)\n"
        "raise_in_callback(m._Interrupted(15))\n"
        "print('--', file=sys.stderr)\n"
        "raise_in_callback(ValueError('something else'))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ours, other = r.stderr.split("--\n")
    assert ours.strip() == "HOOKED"
    assert "Exception ignored" in other and "something else" in other
