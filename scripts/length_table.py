#!/usr/bin/env python3
"""How the method gaps move with stream length: one markdown table from `comac table` folders.

    scripts/length_table.py 20=results/embedded/long-20 100=results/embedded/long-100 ...

Each folder holds the results.json of one `comac table --frames N` run; every cell is the
row's average xM mIoU (mean ± std over its seeds when it ran several) and, below it, the gap to
the Source row of the same benchmark and length. A benchmark a folder did not run is left out.
"""
import json
import sys


def rows_of(path):
    with open(path + "/results.json") as f:
        doc = json.load(f)
    return {b: {r["method"]: r for r in doc[b]} for b in ("s2s", "s2w") if b in doc}


def cell(r, source):
    v = f'{r["avg"]:.1f}'
    if r.get("n", 1) > 1:
        v += f' ± {r["avg_std"]:.1f} ({r["n"]})'
    if source is not None and r is not source:
        v += f' ({r["avg"] - source["avg"]:+.1f})'
    return v


def main(argv):
    if len(argv) < 2 or any("=" not in a for a in argv[1:]):
        sys.exit(__doc__)
    lengths = [(a.split("=", 1)[0], rows_of(a.split("=", 1)[1])) for a in argv[1:]]
    columns = [(b, n, t[b]) for b in ("s2s", "s2w") for n, t in lengths if b in t]
    methods = []
    for _, _, t in columns:
        methods += [m for m in t if m not in methods]
    print("| method | " + " | ".join(f"{b}, {n} frames" for b, n, _ in columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    for m in methods:
        cells = [cell(t[m], t.get("Source")) if m in t else "" for _, _, t in columns]
        print(f"| {m} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv)
