"""What the fast filter's tests share: its inputs, the definition at random texels of every
level by tests/naive.py's direct sums (cached per process, so the CPU and the browser tests sum
each input once), the error measure of benchmarks/run.py, and a mirrored table."""
import functools
import os

import numpy as np

import envbake
import naive
from conftest import DATA
from envbake.lighting import fastfilter
from envbake.lighting.specular import roughness_of_levels
from envbake.sphere.geometry import cube_directions

SIZE, LEVELS = fastfilter.TABLE_SIZE, fastfilter.TABLE_LEVELS
SUN = os.path.join(DATA, "sky_sun.hdr")
TEXELS = 96                     # random texels a level
BOUND = 0.02                    # issue 31: every level >= 1 within 2% mean of the definition
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


def input_path(tmp_path_factory, name):
    if name == "sun":
        return SUN
    from clients import real_hdri
    return real_hdri(tmp_path_factory, name)


@functools.lru_cache(maxsize=None)
def definition(path, level, texels=TEXELS, seed=0):
    """(flat texel indices, the definition there (K, 3)) of `level` of the 256 x 6 chain:
    naive.prefilter_brute_force over every source texel."""
    env = envbake.load_environment(path)
    n = SIZE >> level
    index = np.random.default_rng(seed + level).choice(6 * n * n, min(texels, 6 * n * n), replace=False)
    r = roughness_of_levels(LEVELS)[level]
    dirs = cube_directions(n).reshape(-1, 3)[index]
    return index, naive.prefilter_brute_force(env.kind, env.pixels, dirs, r * r, chunk=32)


def mean_error(got, reference):
    """benchmarks/run.py's measure: mean |Y - Y_ref| / max(Y_ref, 1% of its mean)."""
    y = reference @ LUMINANCE
    return float((np.abs(np.asarray(got, np.float64) @ LUMINANCE - y) / np.maximum(y, 0.01 * y.mean())).mean())


def level_errors(path, chain):
    """Mean error of levels 1 .. of `chain` (a list of (6, n, n, 3)) against the definition."""
    errors = []
    for level in range(1, len(chain)):
        index, reference = definition(path, level)
        errors.append(mean_error(chain[level].reshape(-1, 3)[index], reference))
    return errors


def transposed(tables):
    """The tables with every tap's canonical vector (u0, u1, u2) taken to (u0, u2, u1): the
    lobe mirrored across the plane y = z of the fundamental region, a table read the wrong
    way round."""
    starts = fastfilter.atom_starts(tables.size)
    taps = {}
    for level, words in tables.taps.items():
        k, u, _ = fastfilter.tap_vectors(tables, level)
        addresses, weights = fastfilter.decode_taps(words)
        out = np.zeros_like(addresses)
        for p, t in zip(*np.nonzero(weights)):
            n = tables.size >> int(k[p, t])
            face, col, row = fastfilter.vector_texel(int(u[p, t, 0]), int(u[p, t, 2]), int(u[p, t, 1]), n)
            out[p, t] = starts[int(k[p, t])] + (face * n + row) * n + col
        bits = (words & np.uint32(0xFFFF)).astype(np.uint32)
        taps[level] = (out.astype(np.uint32) << np.uint32(16)) | bits
    return fastfilter.Tables(tables.size, tables.levels, taps, dict(tables.fit, transposed=True))
