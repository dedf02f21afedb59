#!/usr/bin/env python3
"""Seeds pooled over several `comac table` folders of one length: one markdown table.

    scripts/seeds_table.py results/embedded/long-100 results/embedded/long-100-seed3 ...

The forward runs of every folder (its runs/) are pooled by benchmark, method and seed (a seed
found twice is an error: the folders must not overlap). Per benchmark and method: each seed's
average xM mIoU, their mean ± std, and the mean ± std of the per-seed gaps to Source (paired on
the same stream). Then, per benchmark, CoMAC against the best other method by mean: the
per-seed differences, their mean, std and standard error, and on how many seeds CoMAC is ahead.
"""
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from length_table import seed_runs  # noqa: E402


def pooled(paths):
    """{bench: {method label: {seed: xM}}} over the folders' forward runs."""
    out = {}
    for p in paths:
        for (bench, rev, label), by_seed in seed_runs(p).items():
            if rev:
                continue
            cell = out.setdefault(bench, {}).setdefault(label, {})
            for (seed, _stream), v in by_seed.items():
                if seed in cell:
                    sys.exit(f"seed {seed} of {bench} {label} is in more than one folder ({p})")
                cell[seed] = v
    return out


def fmt(xs, sign=""):
    m = f"{statistics.mean(xs):{sign}.2f}"
    return f"{m} ± {statistics.stdev(xs):.2f}" if len(xs) > 1 else m


ORDER = ["source", "tent", "eata", "mmtta_rs", "comac"]


def main(paths):
    if not paths:
        sys.exit(__doc__)
    for bench, methods in sorted(pooled(paths).items()):
        src = methods.get("source", {})
        seeds = sorted({s for v in methods.values() for s in v}, key=int)
        print(f"\n{bench}, seeds {', '.join(seeds)}\n")
        print("| method | " + " | ".join(f"seed {s}" for s in seeds) + " | mean ± std | gap to Source |")
        print("|---" * (len(seeds) + 3) + "|")
        for m in sorted(methods, key=lambda m: (ORDER.index(m) if m in ORDER else len(ORDER), m)):
            v = methods[m]
            row = [f"{v[s]:.2f}" if s in v else "" for s in seeds]
            gaps = [v[s] - src[s] for s in v if s in src]
            gap = "" if m == "source" or not gaps else fmt(gaps, "+")
            print(f"| {m} | " + " | ".join(row) + f" | {fmt(list(v.values()))} | {gap} |")
        if "comac" not in methods:
            continue
        others = {m: v for m, v in methods.items() if m not in ("comac", "source")}
        if not others:
            continue
        best = max(others, key=lambda m: statistics.mean(others[m].values()))
        c, b = methods["comac"], others[best]
        d = [c[s] - b[s] for s in seeds if s in c and s in b]
        sem = statistics.stdev(d) / math.sqrt(len(d)) if len(d) > 1 else float("nan")
        print(f"\nCoMAC - {best} per seed: " + " ".join(f"{x:+.2f}" for x in d) +
              f"; mean {statistics.mean(d):+.2f}, std {statistics.stdev(d) if len(d) > 1 else 0:.2f}, "
              f"standard error {sem:.2f}; CoMAC ahead on {sum(x > 0 for x in d)} of {len(d)} seeds")


if __name__ == "__main__":
    main(sys.argv[1:])
