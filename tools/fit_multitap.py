"""Fit envbake's multi-tap tables (envbake/lighting/tables/multitap_k{2,3,4}.json). Two steps, both
deterministic (the same tables on every run and machine):

1. per (n.v, roughness) node, the K taps (s, lod, w) whose sum of the chain's kernels is nearest
   GGX's true lobe over the sphere (envbake/lighting/multitap.py);
2. per node, keep those taps or fall back to Frostbite's dominant direction, by their error on
   24 synthetic validation environments against the brute-force definition
   (tools/multitap_validation.py): a user who switches to multitap must never lose.

    python tools/fit_multitap.py                 # fit, select and write the three files
    python tools/fit_multitap.py --check 2       # refit rows 0 .. 2 and re-measure the nodes
                                                 # nearest the margin, compare with the files
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import multitap_validation as validation  # noqa: E402  (tools/ is not a package)
from envbake.lighting import multitap  # noqa: E402

FOLDER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "envbake", "lighting", "tables")


def _stored(folder, K):
    with open(os.path.join(folder, multitap.TABLE_FILE.format(K=K))) as f:
        record = json.load(f)
    return record, np.asarray(record["table"]), np.asarray(record["fitted"]), np.asarray(record["keep"], bool)


def _nodes_to_remeasure(record):
    """The kept node with the largest validation ratio and the node the margin dropped with the
    smallest: the two decisions of rule 1 nearest the margin."""
    worst = np.array([[np.inf if x is None else x for x in row] for row in record["validation"]["worst"]])
    keep = np.asarray(record["keep"], bool)
    kept = np.where(keep, worst, -np.inf)
    dropped = np.where(worst > 1 - record["validation"]["patch_margin"], worst, np.inf)
    return [tuple(int(a) for a in np.unravel_index(np.argmax(kept), kept.shape)),
            tuple(int(a) for a in np.unravel_index(np.argmin(dropped), dropped.shape))]


def check(rows, folder):
    """Refit rows 0 .. rows of step 1, and re-measure step 2's nearest decisions of the K = 4
    table on their worst environments; 0 when all agree with the stored files."""
    tables = multitap.fit_tables(rows=rows + 1)
    worst_fit = 0.0
    for K, table in tables.items():
        _, stored, fitted, keep = _stored(folder, K)
        worst_fit = max(worst_fit, float(np.abs(np.round(multitap.relative(table), 6) - fitted[:rows + 1]).max()))
        assert np.array_equal(np.round(multitap.assemble(fitted, keep), 6), stored), \
            f"K = {K}: the stored table is not its fit with the dominant direction at the dropped nodes"
    print(f"rows 0 .. {rows}: largest difference from the stored fits {worst_fit:.3g}")
    record, _, fitted, _ = _stored(folder, 4)
    lut = None
    worst_ratio = 0.0
    margin = 1 - record["validation"]["patch_margin"]
    same_side = True
    for j, i in _nodes_to_remeasure(record):
        index = record["validation"]["environment"][j][i]
        cells = [(y, x) for y in (j - 1, j) for x in (i - 1, i) if 0 <= y < multitap.GRID - 1 and 0 <= x < multitap.GRID - 1]
        [case] = validation.cases([index], cells) if lut is None else [validation.Case(index, lut, cells)]
        lut = case.lut
        together, alone = validation.node_ratios(case, fitted, multitap.dominant_nodes(fitted))
        got = max(together[j, i], alone[j, i])
        want = record["validation"]["worst"][j][i]
        print(f"K = 4, node (roughness row {j}, n.v column {i}) on {case.name}: ratio {got:.6f}, stored {want:.6f}")
        worst_ratio = max(worst_ratio, abs(got - want))
        same_side &= (got < margin) == (want < margin)
    # the ratios are measured through bakes of the validation environments, so a change in
    # the baker (level 0's exact area averages moved them by 2.4e-4) moves them a little:
    # the decisions must stay on their side of the margin, the ratios within 1e-3
    print(f"largest ratio difference {worst_ratio:.3g}; decisions "
          f"{'unchanged' if same_side else 'CHANGED'} (margin {margin:g})")
    return 0 if worst_fit <= 1e-5 and worst_ratio <= 1e-3 and same_side else 1


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", type=int, metavar="ROW",
                        help="refit the roughness rows 0 .. ROW (each row continues the one "
                             "before), re-measure two validation decisions, compare with the files")
    parser.add_argument("--folder", default=FOLDER, help="where the tables are (default: the package)")
    parser.add_argument("--select-only", action="store_true",
                        help="skip step 1: select again from the fits stored in the files")
    args = parser.parse_args()
    if args.check is not None:
        return check(args.check, args.folder)
    start = time.time()

    def say(text):
        print(f"{text} ({time.time() - start:.0f} s)", file=sys.stderr, flush=True)
    done = [0]

    def row_done(n):
        done[0] += n
        say(f"row {done[0]}/{multitap.GRID}")
    if args.select_only:
        tables = {K: _stored(args.folder, K)[2] for K in multitap.TAP_COUNTS}
    else:
        tables = {K: multitap.relative(t) for K, t in multitap.fit_tables(progress=row_done).items()}
    all_cases = validation.cases(progress=lambda name: say(f"validation environment {name}"))
    for K, fitted in tables.items():
        keep, worst, where, _ = validation.select(
            all_cases, fitted, progress=lambda kept, worse: say(f"K = {K}: {kept} nodes kept, {worse} blended cells worse than dominant"))
        final = multitap.assemble(fitted, keep)
        bands = validation.band_ratios(all_cases, final)
        record = multitap.table_record(final, fitted, keep, {
            "environments": validation.ENVIRONMENTS,
            "points_per_cell": validation.POINTS_PER_CELL,
            "patch_margin": validation.PATCH_MARGIN,
            "transition_margin": validation.TRANSITION_MARGIN,
            "worst": [[None if not np.isfinite(x) else round(float(x), 6) for x in row] for row in worst],
            "environment": where.tolist(),
            "bands": np.round(bands, 4).tolist(),
        })
        path = os.path.join(args.folder, multitap.TABLE_FILE.format(K=K))
        with open(path + ".tmp", "w") as f:
            json.dump(record, f, separators=(",", ":"))
            f.write("\n")
        os.replace(path + ".tmp", path)
        say(f"K = {K}: wrote {path}; worst validation ratio to dominant per band (n.v rows "
            f"0-0.25, 0.25-0.5, 0.5-1; roughness 0.1-0.3, 0.3-0.6, 0.6-1): {np.round(bands, 3).tolist()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
