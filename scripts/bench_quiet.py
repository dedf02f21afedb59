#!/usr/bin/env python3
"""Runs a Google Benchmark binary on a shared machine: each benchmark on its own, started when
enough CPUs are idle (others take < 10% of the machine for a 2-thread benchmark, < 45% for a
1-thread one, over half a second; after `wait` seconds it starts anyway), N times, keeping the
fastest run (interference only ever adds time). The merged JSON is rewritten after every run;
each kept run says whether it started quiet ("started_quiet").

usage: bench_quiet.py BINARY FILTER OUT.json [REPS] [WAIT_SECONDS]
"""
import json, re, subprocess, sys, time


def busy_fraction(interval):
    def read():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v), v[3] + v[4]
    t0, i0 = read()
    time.sleep(interval)
    t1, i1 = read()
    return 1.0 - (i1 - i0) / max(t1 - t0, 1)


def wait_quiet(limit, wait):
    end = time.time() + wait
    while time.time() < end:
        if busy_fraction(0.5) < limit:
            return True
    return False


def main():
    binary, flt, out = sys.argv[1:4]
    reps = int(sys.argv[4]) if len(sys.argv) > 4 else 3
    wait = float(sys.argv[5]) if len(sys.argv) > 5 else 30.0
    names = subprocess.run([binary, f"--benchmark_filter={flt}", "--benchmark_list_tests"], check=True,
                           capture_output=True, text=True).stdout.split()
    names = [n for n in names if n.startswith("BM_")]
    best, context = {}, None
    for r in range(reps):
        for name in names:
            quiet = wait_quiet(0.10 if "threads:2" in name else 0.45, wait)
            res = json.loads(subprocess.run([binary, "--benchmark_filter=^" + re.escape(name) + "$",
                                             "--benchmark_format=json"],
                                            check=True, capture_output=True, text=True).stdout)
            context = res["context"]
            context["selection"] = f"fastest of {r + 1} runs per benchmark, each started when the CPUs were idle"
            for b in res["benchmarks"]:
                b["started_quiet"] = quiet
                k = b["name"]
                if k not in best or (b["started_quiet"], -b["real_time"]) > (best[k]["started_quiet"], -best[k]["real_time"]):
                    best[k] = b
            with open(out, "w") as f:
                json.dump({"context": context, "benchmarks": list(best.values())}, f, indent=1)
    for b in best.values():
        extra = {k: v for k, v in b.items() if k in ("FLOP/s", "nbr_per_voxel", "lookups/s", "voxels")}
        print(f'{b["name"]:70s} {b["real_time"]:10.3f} {b["time_unit"]} {"quiet" if b["started_quiet"] else "BUSY "} ' +
              " ".join(f"{k}={v:.4g}" for k, v in extra.items()))


if __name__ == "__main__":
    main()
