#!/usr/bin/env bash
# Kill-and-resume: an adaptation run with --state is killed with SIGKILL at random moments of its
# progress and restarted until it completes; once, the newest state file is also truncated (a
# torn write the run must detect, falling back to the previous state). The final results must
# equal, bit for bit, those of an uninterrupted run with the same state interval.
#   kill_resume.sh COMAC_BINARY HERE [METHOD]   (METHOD: comac by default; latte keeps its window
#   of past frames in the state, so its resume is tested as well)
set -euo pipefail
comac=$1 here=$2 method=${3:-comac}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export COMAC_THREADS=1
RANDOM=20261213
"$comac" pretrain --preset "$here/tiny_preset.json" --out "$tmp/pt" >/dev/null
adapt=("$comac" adapt --method "$method" --ckpt "$tmp/pt/source.ckpt" --state-every 4)
start=$(date +%s%N)
"${adapt[@]}" --out "$tmp/ref" --state "$tmp/state-ref" >/dev/null
ref_ms=$(( ($(date +%s%N) - start) / 1000000 ))

# Kills on the run's progress, read from its state (tests/reliability/kill_at_frames.py), not on
# the clock: each restart is killed once its state has reached one of the next two saves, up to
# a frame's time after it was written (so that kills land at random moments of a frame), and the
# last save before the end is never waited for (a kill always lands before the run completes).
# So every chain of restarts is killed as often whatever the host's load; the final run goes to
# completion.
frames=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["results"][0]["frames"])' "$tmp/ref/s2s.json")
every=4
frame_ms=$(( ref_ms / frames ))
last_target=$(( (frames - 1) / every * every - every ))  # the save before the last one
kills=0 torn=0
for attempt in $(seq 1 13); do
  done_frames=$(python3 "$here/kill_at_frames.py" frames "$tmp/state/$method")
  target=$(( (done_frames / every + 1 + RANDOM % 2) * every ))
  "${adapt[@]}" --out "$tmp/run" --state "$tmp/state" >"$tmp/log.$attempt" 2>&1 &
  pid=$!
  if [ "$attempt" -eq 13 ] || [ "$target" -gt "$last_target" ]; then wait "$pid"; break; fi
  delay_ms=$(( frame_ms * (RANDOM % 100) / 100 ))
  if python3 "$here/kill_at_frames.py" kill "$tmp/state/$method" "$pid" "$target" "$delay_ms"; then
    wait "$pid" 2>/dev/null || true
    kills=$((kills + 1))
    echo "attempt $attempt: from $done_frames frames, killed after the state of frame $target (+${delay_ms} ms)"
    if [ "$torn" -eq 0 ] && [ -f "$tmp/state/$method/state.ckpt" ] && [ -f "$tmp/state/$method/state.prev.ckpt" ]; then
      size=$(stat -c %s "$tmp/state/$method/state.ckpt")
      truncate -s $((size / 2)) "$tmp/state/$method/state.ckpt"
      torn=1
    fi
  else
    wait "$pid"
    break
  fi
done
[ -f "$tmp/run/s2s.json" ] || { echo "the run never completed"; exit 1; }
grep -h "resumed from\|unusable" "$tmp"/log.* | sort | uniq -c | head -20
echo "kills: $kills, torn state: $torn"
[ "$kills" -ge 3 ] || { echo "too few kills to mean anything"; exit 1; }
if [ "$torn" -eq 1 ]; then
  grep -q "unusable" "$tmp"/log.* || { echo "the truncated state was not detected"; exit 1; }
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
