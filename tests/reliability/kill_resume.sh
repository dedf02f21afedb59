#!/usr/bin/env bash
# Kill-and-resume: an adaptation run with --state is killed with SIGKILL at random moments and
# restarted until it completes; once, the newest state file is also truncated (a torn write the
# run must detect, falling back to the previous state). The final results must equal, bit for
# bit, those of an uninterrupted run with the same state interval.
set -euo pipefail
comac=$1 here=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export COMAC_THREADS=1
RANDOM=20261213
"$comac" pretrain --preset "$here/tiny_preset.json" --out "$tmp/pt" >/dev/null
adapt=("$comac" adapt --method comac --ckpt "$tmp/pt/source.ckpt" --state-every 4)
start=$(date +%s%N)
"${adapt[@]}" --out "$tmp/ref" --state "$tmp/state-ref" >/dev/null
ref_ms=$(( ($(date +%s%N) - start) / 1000000 ))

# Up to 12 kills at random moments of a run (a run restarts from its state each time), then
# one run to completion. Each restart has less left to do, so on a fast or lightly loaded host
# a chain can complete before its third kill: then it starts over from no state (at most
# three chains), so that the comparison below always follows at least three kills.
kills=0 torn=0
for chain in 1 2 3; do
  rm -rf "$tmp/run" "$tmp/state"
  kills=0 torn=0
  for attempt in $(seq 1 13); do
    "${adapt[@]}" --out "$tmp/run" --state "$tmp/state" >"$tmp/log.$chain.$attempt" 2>&1 &
    pid=$!
    if [ "$attempt" -eq 13 ]; then wait "$pid"; break; fi
    delay_ms=$(( ref_ms * (10 + RANDOM % 80) / 100 ))
    sleep "$(( delay_ms / 1000 )).$(printf '%03d' $(( delay_ms % 1000 )))"
    if kill -0 "$pid" 2>/dev/null; then
      kill -KILL "$pid" 2>/dev/null || true
      wait "$pid" 2>/dev/null || true
      kills=$((kills + 1))
      if [ "$torn" -eq 0 ] && [ -f "$tmp/state/comac/state.ckpt" ] && [ -f "$tmp/state/comac/state.prev.ckpt" ]; then
        size=$(stat -c %s "$tmp/state/comac/state.ckpt")
        truncate -s $((size / 2)) "$tmp/state/comac/state.ckpt"
        torn=1
      fi
    else
      wait "$pid"
      break
    fi
  done
  [ "$kills" -ge 3 ] && break
  echo "chain $chain completed after $kills kills: starting over"
done
[ -f "$tmp/run/s2s.json" ] || { echo "the run never completed"; exit 1; }
grep -h "resumed from\|unusable" "$tmp"/log."$chain".* | sort | uniq -c | head -20
echo "kills: $kills, torn state: $torn"
[ "$kills" -ge 3 ] || { echo "too few kills to mean anything"; exit 1; }
if [ "$torn" -eq 1 ]; then
  grep -q "unusable" "$tmp"/log."$chain".* || { echo "the truncated state was not detected"; exit 1; }
fi
python3 - "$tmp/ref/s2s.json" "$tmp/run/s2s.json" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))["results"][0]
b = json.load(open(sys.argv[2]))["results"][0]
for key in ("sequences", "average_miou", "frame_miou", "frames", "skipped_updates"):
    if a[key] != b[key]:
        sys.exit(f"{key} differs between the uninterrupted and the killed-and-resumed run")
print("kill/resume: results bit-identical to the uninterrupted run")
PY
