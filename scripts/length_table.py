#!/usr/bin/env python3
"""How the method gaps move with stream length: one markdown table from `comac table` folders.

    scripts/length_table.py 20=results/embedded/long-20 100=results/embedded/long-100 ...

Each folder holds the results.json of one `comac table --frames N` run; every cell is the
row's average xM mIoU (mean ± std over its seeds when it ran several), then in brackets its gap
to the Source row of the same benchmark and length: with several seeds, the mean ± std of the
per-seed gaps (each seed's run against Source's run on the same stream, from the folder's
runs/), which is tighter than the gap of the means when the seeds vary the scenes. A benchmark a
folder did not run is left out.
"""
import glob
import json
import os
import re
import statistics
import sys


RUN = re.compile(r"^(s2s|s2w)(-rev)?_(.+)_seed(\d+)_stream(\d+)_[0-9a-f]+\.json$")


def seed_runs(path):
    """{(bench, rev, method label): {(seed, stream): xM average}} from the folder's run files."""
    out = {}
    for f in glob.glob(path + "/runs/*.json"):
        m = RUN.match(os.path.basename(f))
        if not m:
            continue
        with open(f) as fh:
            r = json.load(fh)["results"][0]
        key = (m.group(1), bool(m.group(2)), r.get("label", r["method"]))
        out.setdefault(key, {})[(m.group(4), m.group(5))] = r["average_miou"]["xm"]
    return out


def rows_of(path):
    with open(path + "/results.json") as f:
        doc = json.load(f)
    return {b: {r["method"]: r for r in doc[b]} for b in ("s2s", "s2w") if b in doc}, seed_runs(path)


def paired_gap(runs, bench, method, rev):
    """Mean ± std of the per-seed gaps to Source, or None without two paired seeds."""
    label = method.lower().replace("-", "_").replace(" rev", "")
    mine = runs.get((bench, rev, label))
    src = runs.get((bench, False, "source"))
    if not mine or not src:
        return None
    gaps = [mine[k] - src[k] for k in mine if k in src]
    return (statistics.mean(gaps), statistics.stdev(gaps)) if len(gaps) > 1 else None


def cell(r, source, runs, bench):
    v = f'{r["avg"]:.1f}'
    if r.get("n", 1) > 1:
        v += f' ± {r["avg_std"]:.1f} ({r["n"]})'
    if source is not None and r is not source:
        g = paired_gap(runs, bench, r["method"], r["method"].endswith(" rev"))
        v += f" ({g[0]:+.1f} ± {g[1]:.1f})" if g else f' ({r["avg"] - source["avg"]:+.1f})'
    return v


def main(argv):
    if len(argv) < 2 or any("=" not in a for a in argv[1:]):
        sys.exit(__doc__)
    lengths = [(a.split("=", 1)[0], rows_of(a.split("=", 1)[1])) for a in argv[1:]]
    columns = [(b, n, t[b], runs) for b in ("s2s", "s2w") for n, (t, runs) in lengths if b in t]
    methods = []
    for _, _, t, _ in columns:
        methods += [m for m in t if m not in methods]
    print("| method | " + " | ".join(f"{b}, {n} frames" for b, n, _, _ in columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    for m in methods:
        cells = [cell(t[m], t.get("Source"), runs, b) if m in t else "" for b, _, t, runs in columns]
        print(f"| {m} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv)
