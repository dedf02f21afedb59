#!/usr/bin/env python3
"""The frame's measured time over its FLOP-bound time, per build and preset, from BM_ComacFrame.

    python3 bench/roofline_report.py --peak PEAK.json NAME=BENCH.json [NAME=BENCH.json ...]

BENCH.json: bench_comac --benchmark_filter=BM_ComacFrame ... --benchmark_out=BENCH.json (its
gflop_* / gbyte_* / ms_* counters, tensor/work_counter.h); NAME labels the build (native,
haswell, portable). PEAK.json: `comac peak --json` of the native build, the host's ceilings
(GEMM GFLOP/s and triad GB/s at 1 and 2 threads): every build is measured against the same
host ceilings, so a slower build shows as further from them.

Per BM_ComacFrame case (preset, threads, tier): the frame's ms (median over repetitions when
there are some), its GFLOP, the FLOP-bound time (GFLOP at the GEMM peak of its thread count),
the ratio, and the three stages that lose the most time to their roof: a stage's roof time is
max(FLOPs / peak, bytes / bandwidth), the time above it is what an optimisation there could win.
Stages that ran side by side (the teacher jobs, one thread each) are held to the one-thread
roof, the frame to its thread count's. Prints Markdown; --json writes the figures.
"""
import argparse
import json
import re
import statistics
import sys


def cases(path):
    doc = json.load(open(path))
    runs = {}
    for b in doc["benchmarks"]:
        if not b["name"].startswith("BM_ComacFrame/"):
            continue
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        key = re.sub(r"/min_time:[^/]+|/real_time(_median)?$", "", b["name"])
        unit = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
        entry = dict(b, frame_ms=b["real_time"] * unit)
        if b.get("run_type") == "aggregate":
            runs[key] = [entry]  # the median stands for the repetitions
        elif not (key in runs and runs[key][0].get("run_type") == "aggregate"):
            runs.setdefault(key, []).append(entry)
    out = {}
    for key, entries in runs.items():
        e = entries[0] if len(entries) == 1 else min(entries, key=lambda x: abs(x["frame_ms"] - statistics.median(
            y["frame_ms"] for y in entries)))
        out[key] = e
    return out, doc.get("context", {})


def report(name, key, b, peak):
    threads = int(re.search(r"threads:(\d+)", key).group(1))
    gemm = peak["gemm_gflops_by_threads"]
    triad = peak["triad_gbs_by_threads"]
    p_frame, p_one, bw_one = gemm[str(threads)], gemm["1"], triad["1"]
    if "gflop_frame" not in b:
        sys.exit(f"{key}: no gflop_frame counter (a bench_comac built before the roofline counters)")
    gflop = b["gflop_frame"]
    bound_ms = 1e3 * gflop / p_frame
    stages = []
    for k, v in b.items():
        if not k.startswith("gflop_") or k == "gflop_frame":
            continue
        s = k[len("gflop_"):]
        ms = b.get("ms_" + s, 0.0)
        gbyte = b.get("gbyte_" + s, 0.0)
        roof_ms = 1e3 * max(v / p_one, gbyte / bw_one)
        stages.append({"stage": s, "ms": ms, "gflop": v, "gbyte": gbyte, "gflops": v / ms * 1e3 if ms else 0.0,
                       "roof_ms": roof_ms, "lost_ms": ms - roof_ms,
                       "percent_of_roof": 100.0 * roof_ms / ms if ms else 0.0})
    stages.sort(key=lambda s: -s["lost_ms"])
    return {"build": name, "case": key, "label": b.get("label", ""), "threads": threads, "frame_ms": b["frame_ms"],
            "gflop": gflop, "flop_bound_ms": bound_ms, "ratio": b["frame_ms"] / bound_ms,
            "gemm_peak_gflops": p_frame, "stages": stages}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--peak", required=True)
    ap.add_argument("--json", default="")
    ap.add_argument("benches", nargs="+", help="NAME=BENCH.json")
    a = ap.parse_args()
    peak = json.load(open(a.peak))
    rows = []
    for nb in a.benches:
        name, path = nb.split("=", 1)
        found, ctx = cases(path)
        for key, b in sorted(found.items()):
            r = report(name, key, b, peak)
            r["simd"] = ctx.get("comac_simd", "?")
            rows.append(r)
    print(f"Host ceilings (`comac peak`, {peak.get('build', '?')}): GEMM "
          + ", ".join(f"{v:.1f} GFLOP/s at {k}" for k, v in peak["gemm_gflops_by_threads"].items())
          + "; triad " + ", ".join(f"{v:.1f} GB/s at {k}" for k, v in peak["triad_gbs_by_threads"].items()) + "\n")
    print("| build (ISA) | case | frame ms | GFLOP | FLOP-bound ms | measured / bound | "
          "three stages furthest above their roof (ms above it, % of roof reached) |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        top = "; ".join(f"{s['stage']} {s['lost_ms']:.0f} ({s['percent_of_roof']:.0f}%)" for s in r["stages"][:3])
        case = re.sub(r"^BM_ComacFrame/", "", r["case"])
        print(f"| {r['build']} ({r['simd']}) | {case} ({r['label']}) | {r['frame_ms']:.1f} | {r['gflop']:.2f} | "
              f"{r['flop_bound_ms']:.1f} | {r['ratio']:.1f} | {top} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"peak": peak, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
