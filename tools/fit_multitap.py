"""Fit envbake's multi-tap tables (envbake/lighting/multitap_k{2,3,4}.json): per (n.v,
roughness) node, the K taps (s, lod, w) whose sum of the chain's kernels is nearest, in the
squared sense over the sphere, to GGX's true lobe (envbake/lighting/multitap.py). Deterministic:
the same tables on every run and machine.

    python tools/fit_multitap.py                 # fit every row and write the three files
    python tools/fit_multitap.py --check 2       # refit rows 0 .. 2, compare with the files
"""
import argparse
import json
import os
import sys
import time

import numpy as np

from envbake.lighting import multitap

FOLDER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "envbake", "lighting")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", type=int, metavar="ROW",
                        help="refit the roughness rows 0 .. ROW (each row continues the one "
                             "before) and compare them with the stored tables")
    parser.add_argument("--folder", default=FOLDER, help="where the tables are (default: the package)")
    args = parser.parse_args()
    if args.check is not None:
        tables = multitap.fit_tables(rows=args.check + 1)
        worst = 0.0
        for K, table in tables.items():
            with open(os.path.join(args.folder, multitap.TABLE_FILE.format(K=K))) as f:
                stored = np.asarray(json.load(f)["table"])[:args.check + 1]
            worst = max(worst, float(np.abs(np.round(table, 6) - stored).max()))
        print(f"rows 0 .. {args.check}: largest difference from the stored tables {worst:.3g}")
        return 0 if worst <= 1e-5 else 1
    start = time.time()
    done = [0]

    def progress(n):
        done[0] += n
        print(f"row {done[0]}/{multitap.GRID} ({time.time() - start:.0f} s)", file=sys.stderr)
    tables = multitap.fit_tables(progress=progress)
    for K, table in tables.items():
        path = os.path.join(args.folder, multitap.TABLE_FILE.format(K=K))
        with open(path + ".tmp", "w") as f:
            json.dump(multitap.table_record(table), f, separators=(",", ":"))
            f.write("\n")
        os.replace(path + ".tmp", path)
        print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
