"""How `check` measures a file against a reference: a deterministic sample of texels and
the relative luminance error per texel,

    +----------------------------------------------------------+
    |  e = |Y_file - Y_ref| / max(Y_ref, 0.01 mean(Y_ref))     |
    +----------------------------------------------------------+

(the floor keeps black texels from dividing by zero), summarised as mean and 99th percentile
in percent."""
import numpy as np

FLOOR = 0.01


def sample_texels(n, count, seed):
    """Flat indices of `count` texels of an n x n cube (all when count >= 6 n^2), the same for
    the same arguments on any machine (PCG64), sorted."""
    total = 6 * n * n
    if count >= total:
        return np.arange(total)
    return np.sort(np.random.default_rng(seed).choice(total, count, replace=False))


def relative_errors(file_values, ref_values, weights):
    """e per texel, from (K, 3) values and the luminance weights."""
    y_file = file_values @ weights
    y_ref = ref_values @ weights
    floor = FLOOR * max(float(np.mean(np.abs(y_ref))), 1e-30)
    return np.abs(y_file - y_ref) / np.maximum(y_ref, floor)


def summarise(errors):
    """(mean, p99) in percent."""
    return float(np.mean(errors) * 100.0), float(np.percentile(errors, 99) * 100.0)


def mean_error(file_values, ref_values, weights):
    """Mean e in percent."""
    return float(np.mean(relative_errors(file_values, ref_values, weights)) * 100.0)


def best_scale(file_values, ref_values, weights):
    """k minimising sum (Y_file - k Y_ref)^2: how much brighter the file is."""
    y_file = file_values @ weights
    y_ref = ref_values @ weights
    return float(np.dot(y_file, y_ref) / max(np.dot(y_ref, y_ref), 1e-300))


def colour_error(file_values, ref_values):
    """Mean e in percent over R, G and B taken one at a time: tells apart directions that
    luminance alone may not (a direction-coded map's mirror images)."""
    return float(np.mean([mean_error(file_values, ref_values, axis) for axis in np.eye(3)]))
