"""Fit the runtime probe filter's taps (envbake/lighting/tables/fastfilter_256x6.npz; the method is in
envbake/lighting/fastfilter.py): for every texel of 1/8 of a face of every level >= 1, the taps
into the B-spline pyramid (sphere/bspline.py) whose sum is nearest to the level's GGX kernel.

The pyramid is linear, so each of its texels is a fixed weighting R_a of the level-0 texels x,
its exact impulse response (computed here as products of the sparse one-step operators). For
the texel r of level i the fit minimises, over the level-0 texels,

    +--------------------------------------------------------------------------------+
    |  E(w) = sum_x (sum_a w_a R_a(x) - K_i(r, x))^2 / (omega_x (kappa_x + eps)^p),   |
    |  kappa_x = K_i(r, x) / omega_x / max(.),  w >= 0,  at most T_i taps             |
    +--------------------------------------------------------------------------------+

with K_i(r, x) the kernel's share of texel x (D(h)(r.l)+ omega_x, normalised to sum 1): a
relative measure (p > 0) that weighs the kernel's faint tail as much as its peak, which is what
a bright source far from r sees; for the wide lobes (p small, eps large) the measure stays nearer
to L2, since their kernel's kink at the horizon defeats a relative one. The candidates are the
pyramid texels of levels k within BETA_i texel spacings of r (the whole sphere for the coarse
levels), the taps chosen greedily (non-negative orthogonal matching pursuit: the candidate most
correlated with the residual, then non-negative least squares on the chosen ones, until T_i) so
that every weight is >= 0 and an output can never go negative. Deterministic: the same tables on
every run.

    python tools/fit_fastfilter.py                    # fit every level, write the table file
    python tools/fit_fastfilter.py --check 3          # refit 3 positions a level, compare
    python tools/fit_fastfilter.py --check 2 --levels 1,3   # ... of levels 1 and 3

BLAS runs on one thread (set below, before numpy loads), so that its sums, and the tables, are
the same on every machine; the positions are shared between --processes.
"""
import argparse
import math
import multiprocessing
import os
import sys
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import numpy as np  # noqa: E402
from numba import njit

from envbake.config import NJIT
from envbake.lighting import fastfilter
from envbake.lighting.specular import roughness_of_levels
from envbake.sphere import bspline
from envbake.sphere.geometry import cube_directions, cube_solid_angles

FOLDER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "envbake", "lighting", "tables")
SIZE, LEVELS = fastfilter.TABLE_SIZE, fastfilter.TABLE_LEVELS
# per level: taps (within the read budget, fastfilter.Tables.reads), the measure's eps and p,
# and the candidates' radius in texel spacings of each pyramid level
FIT = {
    1: dict(taps=102, eps=1e-5, power=2.0, beta=6.0),
    2: dict(taps=83, eps=1e-5, power=2.0, beta=8.0),
    3: dict(taps=83, eps=1e-5, power=2.0, beta=8.0),
    4: dict(taps=83, eps=1e-2, power=1.0, beta=10.0),
    5: dict(taps=83, eps=1e-2, power=1.0, beta=10.0),
}


# --------------------------------------------------------------------------- the pyramid's response

def step_operator(n):
    """One pyramid step as CSR (indptr, indices, data): level k+1 (6 (n/2)^2) from level k
    (6 n^2), flat index (face n + row) n + column."""
    m = n // 2
    slot, texels, weights = bspline.border_taps(n)
    w = bspline.mask_weights(n)
    rows, cols, vals = [], [], []
    for face in range(6):
        for j in range(m):
            for i in range(m):
                r = (face * m + j) * m + i
                for b in range(4):
                    for a in range(4):
                        jj, ii = 2 * j + b, 2 * i + a
                        k = slot[face, jj, ii]
                        if k < 0:
                            rows.append(r)
                            cols.append((face * n + jj - 1) * n + ii - 1)
                            vals.append(w[j, i, b, a])
                        else:
                            for t in range(4):
                                if weights[k, t] != 0.0:
                                    f2, y2, x2 = texels[k, t]
                                    rows.append(r)
                                    cols.append((f2 * n + y2) * n + x2)
                                    vals.append(w[j, i, b, a] * weights[k, t])
    return csr(np.array(rows), np.array(cols), np.array(vals), 6 * m * m)


def csr(rows, cols, vals, nrows):
    """CSR of COO entries (duplicates summed), columns sorted within rows."""
    order = np.lexsort((cols, rows))
    rows, cols, vals = rows[order], cols[order], vals[order]
    keep = np.ones(len(rows), bool)
    keep[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])
    group = np.cumsum(keep) - 1
    vals = np.bincount(group, vals)
    rows, cols = rows[keep], cols[keep]
    indptr = np.zeros(nrows + 1, np.int64)
    np.add.at(indptr, rows + 1, 1)
    return np.cumsum(indptr), cols.astype(np.int64), vals


@njit(**NJIT)
def _matmul(ap, ai, ax, bp, bi, bx, ncols):
    """CSR product A B (Gustavson's row-by-row scatter)."""
    rows = ap.shape[0] - 1
    acc = np.zeros(ncols)
    mark = np.full(ncols, -1, np.int64)
    cols = np.empty(ncols, np.int64)
    out_p = np.zeros(rows + 1, np.int64)
    out_i = []
    out_x = []
    for r in range(rows):
        count = 0
        for p in range(ap[r], ap[r + 1]):
            a = ax[p]
            k = ai[p]
            for q in range(bp[k], bp[k + 1]):
                c = bi[q]
                if mark[c] != r:
                    mark[c] = r
                    cols[count] = c
                    count += 1
                    acc[c] = 0.0
                acc[c] += a * bx[q]
        chosen = np.sort(cols[:count])
        for c in chosen:
            out_i.append(c)
            out_x.append(acc[c])
        out_p[r + 1] = out_p[r] + count
    return out_p, np.array(out_i, np.int64), np.array(out_x)


def responses(size=SIZE):
    """The impulse responses of the atoms: one CSR over the level-0 texels whose row
    start_k + (face n_k + row) n_k + column is that texel of pyramid level k, for the levels
    fastfilter.FIRST_ATOM_LEVEL .. LAST_ATOM_LEVEL, in fastfilter.atom_starts' order."""
    n0 = 6 * size * size
    current = (np.arange(n0 + 1, dtype=np.int64), np.arange(n0, dtype=np.int64), np.ones(n0))
    blocks = []
    for k in range(1, fastfilter.LAST_ATOM_LEVEL + 1):
        step = step_operator(size >> (k - 1))
        current = _matmul(*step, *current, n0)
        if k >= fastfilter.FIRST_ATOM_LEVEL:
            blocks.append(current)
    indptr = [np.zeros(1, np.int64)]
    at = 0
    for p, _, _ in blocks:
        indptr.append(p[1:] + at)
        at += p[-1]
    return (np.concatenate(indptr), np.concatenate([b[1] for b in blocks]),
            np.concatenate([b[2] for b in blocks]))


# --------------------------------------------------------------------------- one position

@njit(**NJIT)
def gram(candidates, ip, ind, dat, weight, target, texels):
    """G_ab = sum_x R_a(x) R_b(x) weight_x and h_a = sum_x R_a(x) weight_x target_x over the
    candidate atoms (rows of the response CSR)."""
    m = candidates.shape[0]
    count = np.zeros(texels + 1, np.int64)
    for a in range(m):
        g = candidates[a]
        for p in range(ip[g], ip[g + 1]):
            count[ind[p] + 1] += 1
    for x in range(texels):
        count[x + 1] += count[x]
    fill = count[:-1].copy()
    who = np.empty(count[texels], np.int64)
    val = np.empty(count[texels])
    h = np.zeros(m)
    for a in range(m):
        g = candidates[a]
        for p in range(ip[g], ip[g + 1]):
            x = ind[p]
            q = fill[x]
            fill[x] += 1
            who[q] = a
            val[q] = dat[p]
            h[a] += dat[p] * weight[x] * target[x]
    G = np.zeros((m, m))
    for x in range(texels):
        w = weight[x]
        for p in range(count[x], count[x + 1]):
            va = val[p] * w
            a = who[p]
            G[a, a] += va * val[p]
            for q in range(p + 1, count[x + 1]):
                b = who[q]
                G[a, b] += va * val[q]
                G[b, a] += va * val[q]
    return G, h


def nnls(G, h, passive=None, tol=1e-12):
    """min 1/2 w'Gw - h'w subject to w >= 0 (Lawson & Hanson's active set, on the normal
    equations); `passive`: indices to start from."""
    n = len(h)
    w = np.zeros(n)
    P = np.zeros(n, bool)
    if passive is not None:
        P[passive] = True
        w = _passive_solve(G, h, P, w)
    scale = max(float(np.abs(h).max()), 1e-300)
    for _ in range(3 * n + 10):
        grad = h - G @ w
        grad[P] = -np.inf
        j = int(np.argmax(grad))
        if grad[j] <= tol * scale:
            break
        P[j] = True
        w = _passive_solve(G, h, P, w)
    return w


def _passive_solve(G, h, P, w):
    """The inner loop of Lawson & Hanson: solve on the passive set, stepping back to keep w >= 0."""
    for _ in range(len(h) + 1):
        idx = np.flatnonzero(P)
        z = np.zeros_like(w)
        z[idx] = np.linalg.solve(G[np.ix_(idx, idx)], h[idx])
        if (z[idx] > 0).all():
            return z
        neg = idx[z[idx] <= 0]
        step = np.min(w[neg] / np.maximum(w[neg] - z[neg], 1e-300))
        w = w + step * (z - w)
        P &= w > 1e-15
        w[~P] = 0.0
        if not P.any():
            return w
    return w


def matching_pursuit(G, h, taps):
    """Non-negative orthogonal matching pursuit: (chosen indices, their weights)."""
    norm = np.sqrt(np.maximum(np.diag(G), 1e-300))
    chosen = []
    w = np.zeros(0)
    for _ in range(taps):
        residual = h - (G[:, chosen] @ w if chosen else 0.0)
        score = residual / norm
        score[chosen] = -np.inf
        a = int(np.argmax(score))
        if score[a] <= 0:
            break
        chosen.append(a)
        idx = np.array(chosen)
        w = nnls(G[np.ix_(idx, idx)], h[idx], passive=np.flatnonzero(np.append(w, 0.0) > 0))
    chosen = np.array(chosen, np.int64)
    keep = w > 0
    return chosen[keep], w[keep]


class Fit:
    """Everything a position's fit needs, built once per process."""

    def __init__(self, size=SIZE):
        self.size = size
        self.response = responses(size)
        self.starts = fastfilter.atom_starts(size)
        self.dirs0 = cube_directions(size).reshape(-1, 3).astype(np.float64)
        self.omega0 = np.ascontiguousarray(
            np.broadcast_to(cube_solid_angles(size), (6, size, size)).reshape(-1), np.float64)
        self.atom_dirs = {k: cube_directions(size >> k).reshape(-1, 3).astype(np.float64)
                          for k in self.starts}

    def kernel(self, r, alpha):
        c = self.dirs0 @ r
        a2 = alpha * alpha
        f = np.clip((1 + c) / 2, 0, 1) * (a2 - 1) + 1
        k = np.maximum(c, 0) / (f * f) * self.omega0
        return k / k.sum()

    def candidates(self, r, beta):
        out = []
        for k, start in self.starts.items():
            rho = min(math.pi, beta * (math.pi / 2) / (self.size >> k))
            out.append(start + np.flatnonzero(self.atom_dirs[k] @ r >= math.cos(rho)))
        return np.concatenate(out).astype(np.int64)

    def position(self, level, col, row, taps, eps, power, beta):
        """(addresses, weights summing to 1) of canonical texel (col, row) of `level`."""
        n = self.size >> level
        alpha = roughness_of_levels(LEVELS)[level] ** 2
        r = np.array(fastfilter.texel_vector(0, col, row, n), np.float64)
        r /= np.linalg.norm(r)
        K = self.kernel(r, alpha)
        density = K / self.omega0
        weight = 1.0 / self.omega0 / (density / density.max() + eps) ** power
        cands = self.candidates(r, beta)
        G, h = gram(cands, *self.response, weight, K, len(K))
        chosen, w = matching_pursuit(G, h, taps)
        order = np.argsort(cands[chosen], kind="stable")
        return cands[chosen][order], w[order] / w.sum()


_FIT = None


def _fit_one(job):
    global _FIT
    if _FIT is None:
        _FIT = Fit()
    level, p = job
    col, row = fastfilter.canonical_positions(SIZE >> level)[p]
    return job, _FIT.position(level, col, row, **FIT[level])


def fit_tables(positions=None, processes=None, progress=None, levels=None):
    """{level: (addresses (P, T), weights (P, T))}: every position of every level (or of
    `levels`), or the first `positions` of each."""
    jobs = []
    levels = list(range(1, LEVELS)) if levels is None else levels
    for level in levels:
        count = len(fastfilter.canonical_positions(SIZE >> level))
        jobs += [(level, p) for p in range(count if positions is None else min(positions, count))]
    jobs.sort(key=lambda j: (-j[0], j[1]))          # wide levels first: their fits take longest
    results = {}
    with multiprocessing.get_context("fork").Pool(processes or os.cpu_count()) as pool:
        for done, (job, value) in enumerate(pool.imap_unordered(_fit_one, jobs, chunksize=4), 1):
            results[job] = value
            if progress:
                progress(done, len(jobs))
    tables = {}
    for level in levels:
        rows = sorted(p for (lv, p) in results if lv == level)
        taps = FIT[level]["taps"]
        addresses = np.zeros((len(rows), taps), np.int64)
        weights = np.zeros((len(rows), taps))
        for p in rows:
            a, w = results[level, p]
            addresses[p, :len(a)] = a
            weights[p, :len(w)] = w
        tables[level] = addresses, weights
    return tables


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", type=int, metavar="COUNT",
                        help="refit the first COUNT positions of each level and compare them with "
                             "the stored table")
    parser.add_argument("--levels", default=None, metavar="I,J,..",
                        help="with --check: only these levels (default every level >= 1)")
    parser.add_argument("--processes", type=int, default=None)
    parser.add_argument("--folder", default=FOLDER, help="where the table goes (default: the package)")
    args = parser.parse_args()
    start = time.time()

    def progress(done, total):
        if done % 50 == 0 or done == total:
            print(f"{done}/{total} positions ({time.time() - start:.0f} s)", file=sys.stderr)
    levels = None if args.levels is None else [int(x) for x in args.levels.split(",")]
    if levels is not None and (args.check is None or not set(levels) <= set(range(1, LEVELS))):
        parser.error(f"--levels goes with --check and names levels 1 to {LEVELS - 1}")
    tables = fit_tables(args.check, args.processes, progress, levels)
    name = fastfilter.TABLE_FILE.format(size=SIZE, levels=LEVELS)
    path = os.path.join(args.folder, name)
    if args.check is not None:
        with open(path, "rb") as f:
            stored = fastfilter.Tables.from_bytes(f.read())
        worst = 0
        for level, (addresses, weights) in tables.items():
            words = fastfilter.encode_taps(addresses, weights)
            count = len(words)
            worst = max(worst, int((stored.taps[level][:count] != words).sum()))
        print(f"{args.check} positions of levels {','.join(map(str, tables))}: {worst} words differ "
              f"from the stored table")
        return 0 if worst == 0 else 1
    taps = {level: fastfilter.encode_taps(a, w) for level, (a, w) in tables.items()}
    record = fastfilter.Tables(SIZE, LEVELS, taps, {"measure": FIT, "hot_ratio": fastfilter.HOT_RATIO,
                                                    "tool": "tools/fit_fastfilter.py"})
    with open(path + ".tmp", "wb") as f:
        f.write(record.to_bytes())
    os.replace(path + ".tmp", path)
    print(f"wrote {path} ({time.time() - start:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
