"""The validation environments of the multi-tap fit, and the rule that picks, at each node of a
table, envbake's fitted taps or Frostbite's dominant direction (tools/fit_multitap.py).

The kernel norm the fit minimises (envbake/lighting/multitap.py) is not the error a user sees:
at low roughness the chain's level 0 is a point sample of the environment, and tap sets that
follow the true lobe in the norm lose to the dominant direction on some environments. So each
node is kept only where it wins on environments the fit has not seen and the benchmark does
not use (not the 18 photographed HDRIs): ENVIRONMENTS synthetic 512 x 256 latlongs of six kinds
(a sky with a sun, a studio of small bright panels, an interior with windows and lamps, a night
of small lights, foliage with sky in its gaps, a log-normal field), each turned about +Y and
mirrored at random. Each is baked as envbake bakes by default (256, 6 levels) and read by
envbake.shade_environment's lookup; the reference is the definition summed over its texels:

    +--------------------------------------------------------------------------+
    |  L_ref(n, v) = sum over texels of L(l) D(h) G2(v, l) / (4 n.v) omega     |
    |  e(p) = sum over RGB of |L_method(p) - L_ref(p)|                         |
    |  ratio(q) = sum_p hat_q(p) e_multitap(p) / sum_p hat_q(p) e_dominant(p)  |
    +--------------------------------------------------------------------------+

over POINTS_PER_CELL points in every cell of the table's (n.v, roughness) grid, hat_q the
bilinear weight of node q (what the shader gives it). The rule:

1. Node q keeps its fitted taps when, on every environment, ratio(q) <= 1 - PATCH_MARGIN both
   with every other node fitted and with every other node the dominant direction (q alone).
2. Every cell between kept and fallen-back nodes (where the shader blends fitted taps with the
   dominant direction) must then be no worse than dominant (1 - TRANSITION_MARGIN) on every
   environment; the kept corners of a cell that is worse fall back, until none is.

A node that falls back holds the dominant direction exactly: every tap at ds = 0 (s is stored
relative to Frostbite's mix factor) and lod = roughness (L - 1), its fitted weights kept, so
the multi-tap lookup there is the dominant lookup, and between two such nodes too.
"""
import math

import numpy as np

import envbake
from envbake.lighting import multitap
from envbake.lighting.specular_lookup import shade
from envbake.render.methods_preview import brute_force
from envbake.sphere.environment import Environment
from envbake.sphere.geometry import latlong_directions

ENVIRONMENTS = 24
WIDTH = 512                    # as the photographed HDRIs the benchmark uses
POINTS_PER_CELL = 48
NOV_MIN = 0.01                 # the benchmark's smallest n.v
PATCH_MARGIN = 0.15            # a kept node beats dominant by at least this on every environment
TRANSITION_MARGIN = 0.0        # a blended cell is at least as good as dominant on every environment
SEED = 2024


# --------------------------------------------------------------------------- environments

def _turn(rng):
    """A random turn about +Y, mirrored in x half the time."""
    a = rng.uniform(0, 2 * math.pi)
    m = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    return m @ np.diag([-1.0, 1, 1]) if rng.uniform() < 0.5 else m


def _noise(d, rng, waves, slope, f_min, f_max):
    """A band-limited random field on the sphere (unit variance): plane waves cos(pi f w.d + phase)
    with amplitudes f^-slope, f log-uniform in [f_min, f_max]."""
    f = np.exp(rng.uniform(math.log(f_min), math.log(f_max), waves))
    w = rng.normal(size=(waves, 3))
    w /= np.linalg.norm(w, axis=1)[:, None]
    phase = rng.uniform(0, 2 * math.pi, waves)
    amp = f ** -slope
    x = np.zeros(d.shape[:-1])
    for k in range(waves):
        x += amp[k] * np.cos(f[k] * math.pi * (d @ w[k]) + phase[k])
    return x / math.sqrt(0.5 * np.sum(amp * amp))


def _towards(elevation, azimuth):
    e, a = math.radians(elevation), math.radians(azimuth)
    return np.array([math.cos(e) * math.sin(a), math.sin(e), -math.cos(e) * math.cos(a)])


def _disc(d, centre, radius):
    return d @ centre >= math.cos(math.radians(radius))


def _rectangle(d, centre, up, half_width, half_height):
    up = np.asarray(up, np.float64) - (np.dot(up, centre)) * centre
    up /= np.linalg.norm(up)
    side = np.cross(up, centre)
    z = np.maximum(d @ centre, 1e-6)
    return ((d @ centre > 0) & (np.abs(d @ side / z) <= math.tan(math.radians(half_width)))
            & (np.abs(d @ up / z) <= math.tan(math.radians(half_height))))


def _sky(d, rng):
    """Zenith to horizon gradient above, textured ground below."""
    y = d[..., 1:2]
    zenith = np.array([0.2, 0.4, 1.0]) * rng.uniform(0.3, 1.5)
    horizon = np.array([1.0, 0.95, 0.9]) * rng.uniform(0.5, 2.0)
    ground = np.array([0.12, 0.1, 0.08]) * rng.uniform(0.3, 3.0)
    upper = horizon + (zenith - horizon) * np.clip(y, 0, 1) ** rng.uniform(0.3, 0.8)
    textured = ground * np.exp(0.5 * _noise(d, rng, 64, 1.0, 4, 80))[..., None]
    lower = textured + (horizon - textured) * np.exp(rng.uniform(4, 20) * np.minimum(y, 0))
    return np.where(y >= 0, upper, lower)


def sky_with_sun(d, rng):
    img = _sky(d, rng)
    if rng.uniform() < 0.6:
        cloud = np.clip(0.6 * _noise(d, rng, 96, 1.2, 2, 60) + rng.uniform(-0.5, 0.5), 0, 1)[..., None]
        img = np.where(d[..., 1:2] > 0, img * (1 - cloud) + cloud * rng.uniform(0.8, 2.0), img)
    sun = _disc(d, _towards(rng.uniform(3, 75), rng.uniform(0, 360)), rng.uniform(0.3, 2.0))
    img[sun] = np.array([1.0, 0.95, 0.85]) * float(img.mean()) * 10 ** rng.uniform(2.5, 4.5)
    return img


def studio(d, rng):
    img = np.full(d.shape[:-1] + (3,), rng.uniform(0.002, 0.05))
    img *= np.exp(0.4 * _noise(d, rng, 32, 1.0, 1, 20))[..., None]
    for _ in range(rng.integers(2, 7)):
        centre = _towards(rng.uniform(-20, 80), rng.uniform(0, 360))
        lit = (_rectangle(d, centre, rng.normal(size=3), rng.uniform(1, 25), rng.uniform(1, 25))
               if rng.uniform() < 0.6 else _disc(d, centre, rng.uniform(0.5, 8)))
        img[lit] = rng.uniform(2, 300) * rng.uniform(0.7, 1.0, 3)
    return img


def interior(d, rng):
    img = (rng.uniform(0.05, 0.6) * np.exp(0.6 * _noise(d, rng, 96, 0.8, 2, 120)))[..., None] \
        * rng.uniform(0.6, 1.0, 3)
    for _ in range(rng.integers(1, 4)):
        window = _rectangle(d, _towards(rng.uniform(-5, 30), rng.uniform(0, 360)), [0, 1, 0],
                            rng.uniform(3, 30), rng.uniform(5, 25))
        img[window] = rng.uniform(5, 60) * np.array([0.9, 0.95, 1.0]) \
            * np.exp(0.3 * _noise(d[window], rng, 16, 1, 4, 40))[:, None]
    for _ in range(rng.integers(0, 6)):
        lamp = _disc(d, _towards(rng.uniform(10, 89), rng.uniform(0, 360)), rng.uniform(0.4, 3))
        img[lamp] = rng.uniform(50, 3000) * np.array([1.0, 0.85, 0.6])
    return img


def night(d, rng):
    img = np.ones(d.shape[:-1] + (3,)) * rng.uniform(0.001, 0.02) \
        * np.exp(0.8 * _noise(d, rng, 64, 0.8, 2, 60))[..., None]
    for _ in range(rng.integers(10, 60)):
        light = _disc(d, _towards(rng.uniform(-30, 40), rng.uniform(0, 360)), rng.uniform(0.2, 1.5))
        img[light] = rng.uniform(5, 500) * rng.uniform(0.5, 1.0, 3)
    return img


def foliage(d, rng):
    sky = _sky(d, rng)
    leaves = _noise(d, rng, 160, 0.6, 4, 200)
    gap = leaves > rng.uniform(0.0, 1.2)
    dark = rng.uniform(0.01, 0.2) * np.exp(0.5 * leaves)[..., None] * np.array([0.5, 0.8, 0.4])
    img = np.where((gap | (d[..., 1] < -0.1))[..., None], sky, dark)
    if rng.uniform() < 0.5:
        sun = _disc(d, _towards(rng.uniform(10, 70), rng.uniform(0, 360)), rng.uniform(0.3, 1.5))
        img[sun & gap] = float(sky.mean()) * 10 ** rng.uniform(2.5, 4)
    return img


def lognormal(d, rng):
    field = _noise(d, rng, 128, rng.uniform(0.5, 1.2), 1, 150)
    return np.exp(rng.uniform(0.8, 2.2) * field)[..., None] * rng.uniform(0.5, 1.0, 3)


KINDS = (sky_with_sun, studio, interior, night, foliage, lognormal)


def environment(index):
    """(name, Environment) of validation environment `index` (deterministic)."""
    rng = np.random.default_rng([SEED, index])
    kind = KINDS[index % len(KINDS)]
    d = latlong_directions(WIDTH, WIDTH // 2) @ _turn(rng).T
    img = np.maximum(kind(d, rng), 0).astype(np.float32)
    return f"{kind.__name__}{index // len(KINDS)}", Environment("latlong", img)


# --------------------------------------------------------------------------- points

def cell_points(index, j, i, grid=multitap.GRID):
    """POINTS_PER_CELL (normals, views, roughness) in cell (roughness row j, n.v column i) of the
    grid, for environment `index`: n.v and roughness uniform in the cell (n.v >= NOV_MIN), the
    view uniform on the sphere, the normal at a uniform azimuth about it."""
    rng = np.random.default_rng([SEED, index, j, i])
    count = POINTS_PER_CELL
    NoV = rng.uniform(max(i / (grid - 1), NOV_MIN), (i + 1) / (grid - 1), count)
    roughness = rng.uniform(j / (grid - 1), (j + 1) / (grid - 1), count)
    v = rng.normal(size=(count, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    helper = np.where(np.abs(v[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t = np.cross(helper, v)
    t /= np.linalg.norm(t, axis=1)[:, None]
    b = np.cross(v, t)
    phi = rng.uniform(0, 2 * math.pi, count)
    sin = np.sqrt(1 - NoV * NoV)
    n = NoV[:, None] * v + (sin * np.cos(phi))[:, None] * t + (sin * np.sin(phi))[:, None] * b
    return n, v, roughness


class Case:
    """One validation environment: its default bake, the points of `cells`, their reference
    and the dominant direction's error there."""

    def __init__(self, index, lut, cells=None, grid=multitap.GRID):
        self.index = index
        self.name, env = environment(index)
        self.chain = envbake.prefilter(env)
        self.lut = lut
        cells = cells if cells is not None else [(j, i) for j in range(grid - 1) for i in range(grid - 1)]
        n, v, r = zip(*(cell_points(index, j, i, grid) for j, i in cells))
        self.n, self.v, self.r = (np.concatenate(x) for x in (n, v, r))
        self.ref = brute_force(env, self.n, self.v, self.r, width=None)
        self.e_dominant = self.errors("dominant")

    def errors(self, method, table=None):
        """e(p) at every point."""
        got = shade(self.chain, self.lut, self.n, self.v, self.r, method, table)
        return np.abs(got - self.ref).sum(axis=1)


def cases(indices=None, cells=None, progress=None):
    """The validation cases (all ENVIRONMENTS by default), sharing envbake's default LUT."""
    lut = envbake.brdf_lut()
    out = []
    for index in (range(ENVIRONMENTS) if indices is None else indices):
        out.append(Case(index, lut, cells))
        if progress:
            progress(out[-1].name)
    return out


# --------------------------------------------------------------------------- the rule

def _footprint(case, grid):
    """Each point's cell (y0, x0) and bilinear fractions (ty, tx), as the shader computes them."""
    NoV = np.einsum("ij,ij->i", case.n, case.v)
    fx = np.clip(np.maximum(NoV, 1e-4), 0, 1) * (grid - 1)
    fy = np.clip(case.r, 0, 1) * (grid - 1)
    x0 = np.minimum(fx.astype(np.int64), grid - 2)
    y0 = np.minimum(fy.astype(np.int64), grid - 2)
    return y0, x0, fy - y0, fx - x0


def node_sums(case, values, grid):
    """sum_p hat_q(p) values(p) for every node q: (grid, grid)."""
    y0, x0, ty, tx = _footprint(case, grid)
    out = np.zeros((grid, grid))
    for dy in (0, 1):
        for dx in (0, 1):
            w = (ty if dy else 1 - ty) * (tx if dx else 1 - tx)
            np.add.at(out, (y0 + dy, x0 + dx), w * values)
    return out


def cell_sums(case, values, grid):
    y0, x0, _, _ = _footprint(case, grid)
    out = np.zeros((grid - 1, grid - 1))
    np.add.at(out, (y0, x0), values)
    return out


def _ratio(num, den):
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1), np.nan)


def node_ratios(case, fitted, fallback):
    """(ratio(q) with every node fitted, ratio(q) alone among fallen-back nodes): (grid, grid)
    each, NaN where no point falls. Alone is computed four nodes' classes at a time: the nodes
    whose (row, column) parities agree share no cell, so a table fitted only at one class gives
    every point of a cell the corner of that class alone."""
    grid = fitted.shape[0]
    den = node_sums(case, case.e_dominant, grid)
    together = _ratio(node_sums(case, case.errors("multitap", fitted), grid), den)
    alone = np.full((grid, grid), np.nan)
    rows, cols = np.indices((grid, grid))
    for a in (0, 1):
        for b in (0, 1):
            cls = (rows % 2 == a) & (cols % 2 == b)
            table = np.where(cls[:, :, None, None], fitted, fallback)
            ratio = _ratio(node_sums(case, case.errors("multitap", table), grid), den)
            alone[cls] = ratio[cls]
    return together, alone


def select(all_cases, fitted, progress=None):
    """(keep (grid, grid) bool, worst ratio per node, the environment index where it is worst,
    worst ratio per cell of the final table) for one relative table (multitap.relative)."""
    grid = fitted.shape[0]
    fallback = multitap.dominant_nodes(fitted)
    worst = np.full((grid, grid), -np.inf)
    where = np.zeros((grid, grid), np.int64)
    for case in all_cases:
        together, alone = node_ratios(case, fitted, fallback)
        ratio = np.fmax(together, alone)
        ratio = np.where(np.isnan(ratio), np.inf, ratio)
        where = np.where(ratio > worst, case.index, where)
        worst = np.maximum(worst, ratio)
    keep = worst <= 1 - PATCH_MARGIN
    while True:
        table = multitap.assemble(fitted, keep)
        cells = np.full((grid - 1, grid - 1), -np.inf)
        for case in all_cases:
            cells = np.fmax(cells, _ratio(cell_sums(case, case.errors("multitap", table), grid),
                                          cell_sums(case, case.e_dominant, grid)))
        kept = keep[:-1, :-1].astype(int) + keep[1:, :-1] + keep[:-1, 1:] + keep[1:, 1:]
        blended = (kept > 0) & (kept < 4)
        worse = blended & ~(cells <= 1 - TRANSITION_MARGIN)
        if progress:
            progress(int(keep.sum()), int(worse.sum()))
        if not worse.any():
            return keep, worst, where, cells
        for y, x in np.argwhere(worse):
            keep[y:y + 2, x:x + 2] = False


BANDS_NOV = (0.0, 0.25, 0.5, 1.0)
BANDS_ROUGHNESS = (0.1, 0.3, 0.6, 1.0)


def band_ratios(all_cases, table):
    """The worst environment's sum e_multitap / sum e_dominant per benchmark band (n.v rows,
    roughness columns): (3, 3)."""
    worst = np.zeros((len(BANDS_NOV) - 1, len(BANDS_ROUGHNESS) - 1))
    for case in all_cases:
        e = case.errors("multitap", table)
        NoV = np.einsum("ij,ij->i", case.n, case.v)
        for a in range(len(BANDS_NOV) - 1):
            for b in range(len(BANDS_ROUGHNESS) - 1):
                sel = ((NoV >= BANDS_NOV[a]) & (NoV < BANDS_NOV[a + 1]) & (case.r >= BANDS_ROUGHNESS[b])
                       & (case.r < BANDS_ROUGHNESS[b + 1]))
                worst[a, b] = max(worst[a, b], e[sel].sum() / case.e_dominant[sel].sum())
    return worst
