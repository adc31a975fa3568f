import numpy as np
import pytest

from envbake.lighting.lut import brdf_lut

import naive


@pytest.fixture(scope="module")
def reference():
    return naive.split_sum_lut(32, 1024, 128)


def test_matches_naive_quadrature(reference):
    lut = brdf_lut(32)
    assert np.abs(lut - reference).max() < 5e-4


def test_furnace_identity_and_smooth_limit():
    lut = brdf_lut(128)
    total = lut[..., 0] + lut[..., 1]
    assert total.max() <= 1.0 + 1e-6
    assert lut.min() >= 0
    # roughness -> 0 (row 0 holds roughness 1/256): no energy is lost at any NoV
    np.testing.assert_allclose(total[0], 1.0, atol=2e-3)
    # at normal incidence and low roughness, Fresnel bias -> 0 and scale -> 1
    assert lut[0, -1, 0] == pytest.approx(1.0, abs=2e-3) and lut[0, -1, 1] < 1e-3
    # energy loss grows with roughness at grazing angles
    assert total[-1, 0] < total[64, 0] < total[0, 0]


def test_multiscatter_and_cloth_layout():
    single = brdf_lut(16)
    ms = brdf_lut(16, multiscatter=True, cloth=True)
    np.testing.assert_allclose(ms[..., 0], single[..., 1], rtol=1e-6)
    np.testing.assert_allclose(ms[..., 1], single.sum(-1), rtol=1e-6)
    assert ms.shape[2] == 3 and ms[..., 2].min() >= 0 and ms[..., 2].max() > 0.1


def test_deterministic_for_any_thread_count():
    from envbake import threads
    runs = []
    for count in (1, 2, 3):            # envbake's worker threads: other chunks of rows each
        threads.set_count(count)
        try:
            runs.append(brdf_lut(32, 256, cloth=True).tobytes())
        finally:
            threads.set_count(threads.default_count())
    assert runs[0] == runs[1] == runs[2]


@pytest.mark.parametrize("ext", ["exr", "dds", "png"])
def test_lut_files_keep_the_axes(run, tmp_path, ext):
    from envbake.io.dds import read_dds
    from envbake.io.images import read_image
    out = tmp_path / f"lut.{ext}"
    r = run("lut", "-o", out, "--size", 16, "--samples", 256)
    assert r.exit_code == 0, r.stderr
    img = read_dds(out).levels[0][0] if ext == "dds" else read_image(out).pixels
    want = brdf_lut(16, 256)
    tol = {"exr": 0, "dds": 1e-3, "png": 1.0 / 65535}[ext]
    np.testing.assert_allclose(img[..., :2], want, atol=tol)
    # row 0 (top, first in the file) is the smoothest: scale + bias ~ 1 at every NoV
    assert np.abs(img[0, :, 0] + img[0, :, 1] - 1).max() < 5e-3


def test_cloth_term_matches_naive_quadrature():
    ref = naive.charlie_dfg(8, 4096, 512)
    got = brdf_lut(8, cloth=True)[..., 2]
    assert np.abs(got - ref).max() < 3e-3
