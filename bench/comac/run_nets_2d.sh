#!/usr/bin/env bash
# Runs each bench_nets_2d benchmark in its own process (peak RSS is process-wide and the
# storage pool keeps its blocks), with repetitions, and prints min / median per benchmark.
#   bench/comac/run_nets_2d.sh [build/bin/bench_comac] [repetitions] [out_dir] [name regex]
set -euo pipefail
bin=${1:-build/bin/bench_comac}
reps=${2:-5}
out=${3:-/tmp/bench_nets_2d}
only=${4:-.}
mkdir -p "$out"
for kind in Forward TrainStep; do
  for net in 0 1; do
    for t in 1 2; do
      name="BM_UNet2D_${kind}/net:${net}/threads:${t}/"
      [[ "$name" =~ $only ]] || continue
      f="$out/${kind}_net${net}_t${t}.json"
      echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)  $name" >&2
      "$bin" --benchmark_filter="^${name}" --benchmark_repetitions="$reps" \
        --benchmark_format=json > "$f"
    done
  done
done
python3 - "$out" <<'PY'
import json, glob, statistics, sys
print(f"{'benchmark':45s} {'min ms':>9s} {'median ms':>9s} {'peak RSS MB':>11s} {'pool MB':>8s} {'allocs/it':>9s}")
for f in sorted(glob.glob(sys.argv[1] + "/*.json")):
    d = json.load(open(f))
    runs = [b for b in d["benchmarks"] if b.get("run_type") == "iteration"]
    if not runs: continue
    t = [b["real_time"] for b in runs]
    print(f"{runs[0]['run_name'] + ' ' + runs[0].get('label',''):45.45s} {min(t):9.1f} {statistics.median(t):9.1f}"
          f" {max(b['peak_rss_MB'] for b in runs):11.0f} {max(b['pool_peak_MB'] for b in runs):8.0f}"
          f" {max(b['pool_os_allocs'] for b in runs):9.2f}")
PY
