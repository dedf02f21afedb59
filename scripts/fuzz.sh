#!/usr/bin/env bash
# Runs every libFuzzer target of a COMAC_FUZZ build: first over its kept corpus
# (fuzz/corpus/<name>/: every seed and every minimised past finding must pass), then SECONDS of
# fresh fuzzing from that corpus into a scratch folder. Two targets at a time (two cores).
# Exit code is non-zero on any finding; the crashing input is kept in build-fuzz/findings/.
#   scripts/fuzz.sh [SECONDS=25] [BUILD_DIR=build-fuzz]
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-25}
build=${2:-build-fuzz}
out="$build/findings"
mkdir -p "$out"
# Input size limits per format: enough for every seed, small enough to keep executions fast.
declare -A max_len=([semantic_kitti]=4096 [calib]=2048 [png]=8192 [checkpoint]=4096 [json_preset]=4096
                    [stream_config]=2048)

run_one() {
  local name=$1 bin="$build/bin/fuzz_$1" corpus="fuzz/corpus/$1" scratch
  scratch=$(mktemp -d)
  local opts=(-max_len="${max_len[$name]:-4096}" -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$out/$name-")
  if ! "$bin" "${opts[@]}" -runs=0 "$corpus" >"$out/$name.corpus.log" 2>&1; then
    echo "fuzz $name: FAILED on its corpus (see $out/$name.corpus.log)"; tail -n 30 "$out/$name.corpus.log"; return 1
  fi
  if ! "$bin" "${opts[@]}" -max_total_time="$secs" -print_final_stats=1 "$scratch" "$corpus" >"$out/$name.log" 2>&1; then
    echo "fuzz $name: FINDING (see $out/$name.log)"; tail -n 40 "$out/$name.log"; rm -rf "$scratch"; return 1
  fi
  rm -rf "$scratch"
  echo "fuzz $name: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$out/$name.log" | grep -o '[0-9]*$') executions in ${secs} s, no finding"
}

names=()
for src in fuzz/fuzz_*.cpp; do n=$(basename "$src" .cpp); names+=("${n#fuzz_}"); done
fail=0
pids=()
for i in "${!names[@]}"; do
  run_one "${names[$i]}" &
  pids+=($!)
  if [ ${#pids[@]} -eq 2 ]; then
    for p in "${pids[@]}"; do wait "$p" || fail=1; done
    pids=()
  fi
done
for p in "${pids[@]}"; do wait "$p" || fail=1; done
[ $fail -eq 0 ] && echo "fuzz: all ${#names[@]} targets clean"
exit $fail
