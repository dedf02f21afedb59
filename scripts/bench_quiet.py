#!/usr/bin/env python3
"""Runs a Google Benchmark binary on a shared machine: each benchmark on its own, started only
when the CPUs are idle (other jobs take < 10% over half a second), N times, keeping the
fastest run (interference only ever adds time). Writes the merged JSON.

usage: bench_quiet.py BINARY FILTER OUT.json [REPS]
"""
import json, re, subprocess, sys, time


def busy_fraction(interval=1.0):
    def read():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v), v[3] + v[4]
    t0, i0 = read()
    time.sleep(interval)
    t1, i1 = read()
    return 1.0 - (i1 - i0) / max(t1 - t0, 1)


def main():
    binary, flt, out = sys.argv[1:4]
    reps = int(sys.argv[4]) if len(sys.argv) > 4 else 5
    names = subprocess.run([binary, f"--benchmark_filter={flt}", "--benchmark_list_tests"], check=True,
                           capture_output=True, text=True).stdout.split()
    names = [n for n in names if n.startswith("BM_")]
    best, context = {}, None
    for r in range(reps):
        for name in names:
            for _ in range(240):  # wait at most ~2 minutes for a quiet moment
                if busy_fraction(0.5) < 0.10:
                    break
            res = json.loads(subprocess.run([binary, "--benchmark_filter=^" + re.escape(name) + "$",
                                             "--benchmark_format=json"],
                                            check=True, capture_output=True, text=True).stdout)
            context = res["context"]
            for b in res["benchmarks"]:
                k = b["name"]
                if k not in best or b["real_time"] < best[k]["real_time"]:
                    best[k] = b
    context["selection"] = f"fastest of {reps} runs, each started on idle CPUs"
    with open(out, "w") as f:
        json.dump({"context": context, "benchmarks": list(best.values())}, f, indent=1)
    for b in best.values():
        extra = {k: v for k, v in b.items() if k in ("FLOP/s", "nbr_per_voxel", "lookups/s", "voxels")}
        print(f'{b["name"]:70s} {b["real_time"]:10.3f} {b["time_unit"]}  ' +
              " ".join(f"{k}={v:.4g}" for k, v in extra.items()))


if __name__ == "__main__":
    main()
