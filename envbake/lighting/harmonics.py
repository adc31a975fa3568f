"""Real spherical harmonics and SH irradiance (Ramamoorthi & Hanrahan 2001).

Basis (SPEC.md): real, orthonormal, no Condon-Shortley phase, index k = l*l + l + m, polar axis
+Z of the world frame:

    Y_lm = sqrt(2) K_lm Q_l^|m|(z) Re[(x + iy)^m]        m > 0
    Y_l0 =         K_l0 Q_l^0(z)
    Y_lm = sqrt(2) K_lm Q_l^|m|(z) Im[(x + iy)^|m|]      m < 0

with K_lm = sqrt((2l+1)/(4 pi) (l-|m|)!/(l+|m|)!) and Q_l^m = P_l^m / sin^m(theta) the
associated Legendre function without the phase, from the usual recurrences
Q_m^m = (2m-1)!!, Q_{m+1}^m = (2m+1) z Q_m^m, (l-m) Q_l^m = (2l-1) z Q_{l-1}^m - (l+m-1) Q_{l-2}^m.

Radiance coefficients L_lm = sum over texels of L Y_lm omega (exact texel solid angles).
Irradiance E(n) = sum A_l L_lm Y_lm(n), A_l the clamped-cosine's zonal coefficients; every
irradiance envbake stores is E/pi, so the stored coefficients are (A_l/pi) w_l L_lm.
"""
import math

import numpy as np
from numba import njit

from ..config import NJIT, SH_MAX_BANDS
from ..errors import UsageError
from ..threads import for_rows
from ..sphere.geometry import (apply_frame, cube_directions, cube_solid_angles, latlong_direction,
                               lattice_code, texel_direction)

BASIS_SENTENCE = ("real, orthonormal, no Condon-Shortley phase, ordered by band l then m = -l..l; "
                  "Y00 = 0.282095, Y1-1 = 0.488603 y, Y10 = 0.488603 z, Y11 = 0.488603 x, "
                  "Y2-2 = 1.092548 xy, Y2-1 = 1.092548 yz, Y20 = 0.315392 (3z^2 - 1), "
                  "Y21 = 1.092548 xz, Y22 = 0.546274 (x^2 - y^2); world frame right-handed, +Y up")
WINDOWS = ("none", "hann", "lanczos", "sinc4")


def normalisation(bands):
    """K_lm for 0 <= m <= l < bands, shape (bands, bands)."""
    K = np.zeros((bands, bands))
    for l in range(bands):
        for m in range(l + 1):
            K[l, m] = math.sqrt((2 * l + 1) / (4 * math.pi) * math.factorial(l - m) / math.factorial(l + m))
    return K


@njit(**NJIT)
def sh_eval(bands, K, x, y, z, out):
    """Write Y_k(x, y, z), k < bands^2, into out (see the module docstring): in the kernels,
    for one direction; sh_basis runs it with numpy on arrays x, y, z (N,), out (bands^2, N)."""
    sqrt2 = math.sqrt(2.0)
    c = 1.0           # Re (x + iy)^m
    s = 0.0           # Im (x + iy)^m
    qmm = 1.0         # Q_m^m = (2m - 1)!!
    for m in range(bands):
        if m > 0:
            c, s = c * x - s * y, c * y + s * x
            qmm *= 2 * m - 1
        q2 = 0.0
        q1 = 0.0
        for l in range(m, bands):
            if l == m:
                q = qmm
            elif l == m + 1:
                q = (2 * m + 1) * z * qmm
            else:
                q = ((2 * l - 1) * z * q1 - (l + m - 1) * q2) / (l - m)
            q2 = q1
            q1 = q
            base = l * l + l
            if m == 0:
                out[base] = K[l, 0] * q
            else:
                out[base + m] = sqrt2 * K[l, m] * q * c
                out[base - m] = sqrt2 * K[l, m] * q * s


def sh_basis(bands, dirs, chunk=1 << 16):
    """Y_k for an (..., 3) array of unit directions: (..., bands^2). sh_eval's own lines run
    by numpy on whole arrays (chunks of directions): the same operations in the same order
    per direction, so the same bits as the kernels, and no kernel to compile."""
    K = normalisation(bands)
    flat = np.asarray(dirs, np.float64).reshape(-1, 3)
    out = np.empty((flat.shape[0], bands * bands))
    rows = np.empty((bands * bands, min(chunk, flat.shape[0])))
    for start in range(0, flat.shape[0], chunk):
        d = flat[start:start + chunk]
        block = rows[:, :d.shape[0]]
        sh_eval.py_func(bands, K, d[:, 0], d[:, 1], d[:, 2], block)
        out[start:start + d.shape[0]] = block.T
    return out.reshape(dirs.shape[:-1] + (bands * bands,))


@njit(**NJIT)
def _project_latlong_rows(row0, row1, img, bands, K, frame, partial):
    """Rows row0 .. row1 - 1 of a latlong's sum of L Y_k omega, one (bands^2, 3) per row."""
    h, w = img.shape[0], img.shape[1]
    nk = bands * bands
    y_row = np.empty(nk)
    for j in range(row0, row1):
        t0 = math.pi * j / h
        t1 = math.pi * (j + 1) / h
        omega = (2.0 * math.pi / w) * (math.cos(t0) - math.cos(t1))
        v = (j + 0.5) / h
        for i in range(w):
            x, y, z = latlong_direction((i + 0.5) / w, v)
            x, y, z = apply_frame(frame, x, y, z)
            sh_eval(bands, K, x, y, z, y_row)
            for k in range(nk):
                f = y_row[k] * omega
                partial[j, k, 0] += img[j, i, 0] * f
                partial[j, k, 1] += img[j, i, 1] * f
                partial[j, k, 2] += img[j, i, 2] * f


@njit(**NJIT)
def _project_cube_rows(row0, row1, faces, lattice, omega, bands, K, frame, partial):
    """Rows row0 .. row1 - 1 of the 6 n face rows of a cube (face-major), as the latlong's."""
    n = faces.shape[1]
    nk = bands * bands
    y_row = np.empty(nk)
    for fj in range(row0, row1):
        face = fj // n
        j = fj % n
        for i in range(n):
            x, y, z = texel_direction(lattice, face, i, j, n)
            x, y, z = apply_frame(frame, x, y, z)
            sh_eval(bands, K, x, y, z, y_row)
            for k in range(nk):
                f = y_row[k] * omega[j, i]
                partial[fj, k, 0] += faces[face, j, i, 0] * f
                partial[fj, k, 1] += faces[face, j, i, 1] * f
                partial[fj, k, 2] += faces[face, j, i, 2] * f


def _frame_of(env):
    frame = getattr(env, "frame", None)
    return np.eye(3) if frame is None else np.ascontiguousarray(frame, np.float64)


def check_bands(bands):
    if not 1 <= bands <= SH_MAX_BANDS:
        raise UsageError(f"--bands {bands} is out of range; use 1 to {SH_MAX_BANDS}")


def project(env, bands=3):
    """Radiance coefficients L_lm in the world frame, shape (bands^2, 3), of an environment
    (latlong or cube on any lattice, through its frame), each texel weighted by its exact
    solid angle."""
    check_bands(bands)
    K = normalisation(bands)
    img = np.ascontiguousarray(env.pixels, np.float32)
    frame = _frame_of(env)
    rows = 6 * img.shape[1] if env.kind == "cube" else img.shape[0]
    partial = np.zeros((rows, bands * bands, 3))
    if env.kind == "cube":
        lattice = getattr(env, "lattice", "gl")
        omega = np.ascontiguousarray(cube_solid_angles(img.shape[1], lattice), np.float64)
        for_rows(_project_cube_rows, rows, img, lattice_code(lattice), omega, bands, K, frame,
                 partial)
    else:
        for_rows(_project_latlong_rows, rows, img, bands, K, frame, partial)
    # rows summed here, in a fixed order, so the result does not depend on the thread count
    return partial.sum(axis=0)


def band_of(bands):
    """Band l of each coefficient index k < bands^2."""
    return np.repeat(np.arange(bands), 2 * np.arange(bands) + 1)


def cosine_lobe(bands):
    """A_l of the clamped cosine max(0, cos): pi, 2pi/3, then 0 for odd l and, for even l,
    2 pi (-1)^(l/2 - 1) / ((l + 2)(l - 1)) * l! / (2^l ((l/2)!)^2)  (Ramamoorthi & Hanrahan)."""
    A = np.zeros(bands)
    for l in range(bands):
        if l == 0:
            A[l] = math.pi
        elif l == 1:
            A[l] = 2 * math.pi / 3
        elif l % 2 == 0:
            A[l] = (2 * math.pi * (-1) ** (l // 2 - 1) / ((l + 2) * (l - 1))
                    * math.factorial(l) / (2 ** l * math.factorial(l // 2) ** 2))
    return A


def window_weights(kind, strength, bands):
    """Per-band window w_l, x = strength * l / bands (strength 0: no windowing; at strength =
    bands every band above 0 is gone). hann: (1 + cos pi x)/2; lanczos: sinc x; sinc4: sinc^4 x
    (Sloan, "Stupid Spherical Harmonics Tricks", 2008), all 0 for x >= 1."""
    if kind not in WINDOWS:
        raise UsageError(f"--window {kind!r} is not one of auto, {', '.join(WINDOWS)}")
    l = np.arange(bands, dtype=np.float64)
    if kind == "none" or strength <= 0:
        return np.ones(bands)
    x = strength * l / bands
    sinc = np.sinc(x)          # numpy's sinc is sin(pi x)/(pi x)
    w = {"hann": 0.5 * (1 + np.cos(np.pi * np.minimum(x, 1))), "lanczos": sinc, "sinc4": sinc ** 4}[kind]
    return np.where(x < 1, w, 0.0)


def irradiance_coefficients(radiance, window):
    """Coefficients of the stored irradiance E/pi: (A_l / pi) w_l L_lm."""
    bands = int(round(math.sqrt(radiance.shape[0])))
    w = window_weights(window["kind"], window.get("strength", 0.0), bands)
    return ((cosine_lobe(bands) / math.pi) * w)[band_of(bands)][:, None] * radiance


_CHECK_DIRECTIONS = {}


def _check_basis(bands):
    if bands not in _CHECK_DIRECTIONS:
        _CHECK_DIRECTIONS[bands] = sh_basis(bands, cube_directions(64).reshape(-1, 3))
    return _CHECK_DIRECTIONS[bands]


def min_irradiance(radiance, window):
    """Smallest E/pi of any channel over 6 x 64 x 64 directions."""
    bands = int(round(math.sqrt(radiance.shape[0])))
    return float((_check_basis(bands) @ irradiance_coefficients(radiance, window)).min())


def auto_window(radiance, kind="hann"):
    """The weakest window (smallest strength) whose irradiance is non-negative everywhere;
    {'kind': 'none'} when the plain SH already is."""
    bands = int(round(math.sqrt(radiance.shape[0])))
    tolerance = 0.0
    if min_irradiance(radiance, {"kind": "none"}) >= tolerance:
        return {"kind": "none"}
    lo, hi = 0.0, float(bands)      # at strength = bands only the constant band is left
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if min_irradiance(radiance, {"kind": kind, "strength": mid}) >= tolerance:
            hi = mid
        else:
            lo = mid
    return {"kind": kind, "strength": hi}


def resolve_window(radiance, kind, strength=None):
    """The window dict written to the JSON: auto, none, or a kind with a strength."""
    if kind == "auto":
        return auto_window(radiance)
    if kind == "none":
        return {"kind": "none"}
    window_weights(kind, 1.0, 1)
    if strength is None:
        strength = 1.0
    if not 0 <= strength <= SH_MAX_BANDS:
        raise UsageError(f"--window-strength {strength} is out of range 0..{SH_MAX_BANDS}")
    return {"kind": kind, "strength": float(strength)}


def evaluate_cube(coefficients, size, lattice="gl"):
    """Evaluate coefficients (bands^2, 3) at every texel of a cube: (6, size, size, 3)."""
    bands = int(round(math.sqrt(coefficients.shape[0])))
    basis = sh_basis(bands, cube_directions(size, lattice))
    return np.ascontiguousarray(basis @ coefficients, np.float32)


# --------------------------------------------------------------------------- exact irradiance

@njit(**NJIT)
def _cosine_rows(row0, row1, out_dirs, src_dirs, src_energy, out):
    """E/pi at out_dirs[row0:row1] = (1/pi) sum_j L_j omega_j max(0, n . w_j)."""
    inv_pi = 1.0 / math.pi
    for i in range(row0, row1):
        nx, ny, nz = out_dirs[i, 0], out_dirs[i, 1], out_dirs[i, 2]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for j in range(src_dirs.shape[0]):
            c = nx * src_dirs[j, 0] + ny * src_dirs[j, 1] + nz * src_dirs[j, 2]
            if c > 0.0:
                a0 += c * src_energy[j, 0]
                a1 += c * src_energy[j, 1]
                a2 += c * src_energy[j, 2]
        out[i, 0] = a0 * inv_pi
        out[i, 1] = a1 * inv_pi
        out[i, 2] = a2 * inv_pi


def exact_irradiance(env, size, lattice="gl", source_size=64):
    """Irradiance cube (E/pi) on `lattice` by direct clamped-cosine convolution of the
    environment (irradiance_at at every texel)."""
    return irradiance_at(env, cube_directions(size, lattice).reshape(-1, 3),
                         source_size).reshape(6, size, size, 3)


def irradiance_at(env, dirs, source_size=64):
    """E/pi at world directions `dirs` (K, 3) by direct clamped-cosine convolution of the
    environment, after exact (energy-keeping) 2x2 reductions to at most `source_size` per
    face (or 4x that in width); an OpenEXR cube is first area-resampled to the 'gl' lattice."""
    from ..sphere.geometry import latlong_directions, latlong_solid_angles
    from ..sphere.resample import Source, downsample_cube, downsample_latlong, to_cube
    img = np.ascontiguousarray(env.pixels, np.float32)
    if env.kind == "cube":
        if getattr(env, "lattice", "gl") == "exr":
            img = to_cube(Source("cube", img, "exr"), 1 << (img.shape[1].bit_length() - 1))
        while img.shape[1] > source_size and img.shape[1] % 2 == 0:
            img = downsample_cube(img)
        src_dirs = cube_directions(img.shape[1]).reshape(-1, 3)
        omega = np.broadcast_to(cube_solid_angles(img.shape[1]), img.shape[:3]).reshape(-1)
    else:
        while img.shape[1] > 4 * source_size and img.shape[1] % 2 == 0 and img.shape[0] % 2 == 0:
            img = downsample_latlong(img)
        h, w = img.shape[:2]
        src_dirs = latlong_directions(w, h).reshape(-1, 3)
        omega = np.broadcast_to(latlong_solid_angles(w, h)[:, None], (h, w)).reshape(-1)
    src_dirs = src_dirs @ _frame_of(env).T
    energy = img.reshape(-1, 3).astype(np.float64) * omega[:, None]
    dirs = np.ascontiguousarray(dirs, np.float64)
    out = np.empty((dirs.shape[0], 3), np.float32)
    for_rows(_cosine_rows, dirs.shape[0], dirs, np.ascontiguousarray(src_dirs, np.float64),
             np.ascontiguousarray(energy, np.float64), out)
    return out
