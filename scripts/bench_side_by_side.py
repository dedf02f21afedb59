#!/usr/bin/env python3
"""Two builds of one Google Benchmark binary measured side by side in one session: old, new,
old, new, ... (ROUNDS rounds), each invocation with REPS repetitions. Per invocation the fastest
repetition is kept (on a shared VM interference only ever adds time), then the median over the
invocations; the ratio is new over old per benchmark, and "best" pairs each binary's fastest
benchmark of the filter (e.g. the best teacher_jobs of each). The load average is recorded
before every round. The JSON is rewritten after every invocation.

usage: bench_side_by_side.py OLD_BIN NEW_BIN FILTER OUT.json [ROUNDS] [REPS] [--old-label S] [--new-label S]
"""
import json, re, statistics, subprocess, sys, time


def run(binary, flt, reps):
    out = subprocess.run([binary, "--benchmark_filter=" + flt, "--benchmark_repetitions=%d" % reps,
                          "--benchmark_format=json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def fastest(result):
    best = {}
    for b in result["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        name = re.sub(r"/min_time:[0-9.]+|/real_time", "", b["run_name"])
        ms = b["real_time"] if b.get("time_unit") == "ms" else b["real_time"] / 1e6
        best[name] = min(best.get(name, ms), ms)
    return best


def summarise(runs):
    per = {}
    for r in runs:
        for name, ms in fastest(r["result"]).items():
            per.setdefault(name, {}).setdefault(r["binary"], []).append(ms)
    summary = {}
    for name, d in per.items():
        s = {k + "_ms_per_invocation_fastest": v for k, v in d.items()}
        for k, v in d.items():
            s[k + "_ms"] = round(statistics.median(v), 2)
        if "old_ms" in s and "new_ms" in s:
            s["ratio_new_over_old"] = round(s["new_ms"] / s["old_ms"], 3)
        summary[name] = s
    best = {}
    for k in ("old", "new"):
        have = [(s[k + "_ms"], n) for n, s in summary.items() if k + "_ms" in s]
        if have:
            best[k], best[k + "_ms"] = min(have)[1], min(have)[0]
    if "old_ms" in best and "new_ms" in best:
        best["ratio"] = round(best["new_ms"] / best["old_ms"], 3)
    return summary, best


def main(argv):
    labels = {"old": "", "new": ""}
    args = []
    i = 0
    while i < len(argv):
        if argv[i] in ("--old-label", "--new-label"):
            labels[argv[i][2:5]] = argv[i + 1]
            i += 2
        else:
            args.append(argv[i])
            i += 1
    if len(args) < 4:
        sys.exit(__doc__)
    old, new, flt, out = args[:4]
    rounds = int(args[4]) if len(args) > 4 else 3
    reps = int(args[5]) if len(args) > 5 else 4
    doc = {"what": __doc__.split("\n\n")[0], "old": labels["old"] or old, "new": labels["new"] or new,
           "filter": flt, "load": [], "runs": []}
    for rnd in range(1, rounds + 1):
        doc["load"].append("round %d %s" % (rnd, open("/proc/loadavg").read().strip()))
        for binary, path in (("old", old), ("new", new)):
            t0 = time.time()
            doc["runs"].append({"round": rnd, "binary": binary, "result": run(path, flt, reps)})
            print("round %d %s %.0f s" % (rnd, binary, time.time() - t0), file=sys.stderr)
            doc["summary"], doc["best"] = summarise(doc["runs"])
            with open(out, "w") as f:
                json.dump(doc, f, indent=1)
    doc["load"].append("end %s" % open("/proc/loadavg").read().strip())
    with open(out, "w") as f:
        json.dump(doc, f, indent=1)
    print(json.dumps({"summary": {n: {k: v for k, v in s.items() if not k.endswith("fastest")}
                                  for n, s in doc["summary"].items()}, "best": doc["best"]}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
