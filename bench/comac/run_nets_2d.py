#!/usr/bin/env python3
"""Runs bench_comac's 2D-network benchmarks one per process (peak RSS is process-wide and the
storage pool keeps its blocks) on a shared machine: before each process it waits for idle CPUs
(others take < --idle of them over one second; at most --max-wait seconds, then runs anyway and
says so), runs --reps repetitions, and prints min / median per benchmark with the memory
counters and the machine's load as it was. Writes the merged JSON to --out.

usage: run_nets_2d.py [--bin build/bin/bench_comac] [--reps 5] [--filter REGEX] [--out FILE]
"""
import argparse, json, os, re, statistics, subprocess, sys, time


sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from bench_quiet import busy_fraction  # noqa: E402  (one reader of /proc/stat)


def wait_idle(idle, max_wait):
    start, b = time.time(), busy_fraction(1.0)
    while b >= idle and time.time() - start < max_wait:
        b = busy_fraction(1.0)
    return b, time.time() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/bin/bench_comac")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--filter", default=".")
    ap.add_argument("--out", default="/tmp/bench_nets_2d.json")
    ap.add_argument("--idle", type=float, default=0.10)
    ap.add_argument("--max-wait", type=float, default=300)
    a = ap.parse_args()
    names = [f"BM_UNet2D_{k}/net:{n}/threads:{t}" for k in ("Forward", "TrainStep") for n in (0, 1) for t in (1, 2)]
    merged, rows = {"benchmarks": []}, []
    for name in names:
        if not re.search(a.filter, name):
            continue
        busy, waited = wait_idle(a.idle, a.max_wait)
        load = open("/proc/loadavg").read().split()[:3]
        res = json.loads(subprocess.run([a.bin, f"--benchmark_filter=^{name}/", f"--benchmark_repetitions={a.reps}",
                                         "--benchmark_format=json"], check=True, capture_output=True,
                                        text=True).stdout)
        merged["context"] = res["context"]
        runs = [b for b in res["benchmarks"] if b.get("run_type") == "iteration"]
        for b in runs:
            b["machine_busy_before"], b["loadavg_before"], b["waited_s"] = busy, " ".join(load), waited
        merged["benchmarks"] += runs
        t = [b["real_time"] for b in runs]
        rows.append((name + " " + runs[0].get("label", ""), min(t), statistics.median(t),
                     max(b["peak_rss_MB"] for b in runs), max(b["pool_live_peak_MB"] for b in runs),
                     max(b["pool_os_allocs"] for b in runs), busy, " ".join(load)))
        with open(a.out, "w") as f:
            json.dump(merged, f, indent=1)
    print(f"{'benchmark':58s} {'min ms':>8s} {'med ms':>8s} {'RSS MB':>7s} {'live MB':>7s} {'allocs':>6s}  busy  load")
    for r in rows:
        print(f"{r[0]:58.58s} {r[1]:8.1f} {r[2]:8.1f} {r[3]:7.0f} {r[4]:7.0f} {r[5]:6.2f}  {r[6]:.2f}  {r[7]}")


if __name__ == "__main__":
    main()
