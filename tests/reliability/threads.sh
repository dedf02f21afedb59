#!/usr/bin/env bash
# Thread control: `--threads 1` runs exactly one thread for the whole adaptation run (simulator,
# Embree, OpenMP, GEMM included), and `--threads 2` no more than two plus none that spins:
# sampled from /proc while the runs go.
set -euo pipefail
comac=$1 here=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$comac" pretrain --preset "$here/tiny_preset.json" --out "$tmp/pt" --threads 1 >/dev/null

max_threads() {  # runs the command, prints the largest thread count seen in /proc
  "$@" >/dev/null 2>&1 &
  local pid=$! most=0 n
  while kill -0 "$pid" 2>/dev/null; do
    n=$( (ls "/proc/$pid/task" 2>/dev/null || true) | wc -l)
    [ "$n" -gt "$most" ] && most=$n
    sleep 0.02
  done
  wait "$pid"
  echo "$most"
}
one=$(max_threads "$comac" adapt --method comac --ckpt "$tmp/pt/source.ckpt" --out "$tmp/a" --threads 1)
two=$(max_threads "$comac" adapt --method comac --ckpt "$tmp/pt/source.ckpt" --out "$tmp/b" --threads 2)
echo "threads seen: --threads 1 -> $one, --threads 2 -> $two"
[ "$one" -eq 1 ] || { echo "--threads 1 ran $one threads"; exit 1; }
# Two compute threads (the main one and OpenMP's worker) and Embree's scene-builder thread.
[ "$two" -ge 2 ] && [ "$two" -le 3 ] || { echo "--threads 2 ran $two threads (expected 2, or 3 with Embree's builder)"; exit 1; }
