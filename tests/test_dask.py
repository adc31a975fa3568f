"""examples/dask_bake.py on a dask.distributed LocalCluster: the outputs are byte for byte the
command line's, and a bad input is reported while the others are baked."""
import os
import shutil
import subprocess
import sys

import pytest

from conftest import DATA, REPO, invoke

pytest.importorskip("distributed")
EXAMPLE = os.path.join(REPO, "examples", "dask_bake.py")


def files(folder):
    return {n: open(os.path.join(folder, n), "rb").read() for n in sorted(os.listdir(folder))}


def test_dask_bake_matches_the_cli(tmp_path):
    from dask.distributed import LocalCluster
    hdris = tmp_path / "hdri"
    hdris.mkdir()
    for name in ("sky_sun.hdr", "constant.exr"):
        shutil.copy(os.path.join(DATA, name), hdris / name)
    (hdris / "broken.exr").write_bytes(b"not an image" * 10)
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None,
                      processes=True) as cluster:
        r = subprocess.run([sys.executable, EXAMPLE, str(hdris), str(tmp_path / "out"),
                            "--scheduler", cluster.scheduler_address, "--size", "32"],
                           capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 1, r.stderr                    # broken.exr failed, the others not
    assert "broken.exr: failed:" in r.stderr and "not an image" in r.stderr
    assert sorted(os.listdir(tmp_path / "out")) == ["constant", "sky_sun"]
    for name in ("sky_sun.hdr", "constant.exr"):
        stem = os.path.splitext(name)[0]
        cli = tmp_path / f"cli_{stem}"
        assert invoke("bake", hdris / name, "-o", cli, "--size", "32").exit_code == 0
        got, want = files(tmp_path / "out" / stem), files(cli)
        assert list(got) == ["brdf_lut.dds", "irradiance.dds", "manifest.json", "sh.json",
                             "specular.dds"]
        assert got == want, stem
