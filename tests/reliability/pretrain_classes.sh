#!/usr/bin/env bash
# comac pretrain --classes and --iterations: the checkpoint's preset says what was trained (the
# class set, the name <preset>-<classes>, the iteration count), adaptation takes it on its own
# benchmark, and another benchmark's run is refused with the command that makes its model.
set -euo pipefail
comac=$1 here=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$comac" pretrain --preset "$here/tiny_preset.json" --classes s2w --iterations 3 --out "$tmp/pt" --threads 1 >/dev/null
python3 - "$tmp/pt/pretrain.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
p = d["preset"]
assert p["name"] == "tiny-test-s2w", p["name"]
assert p["classes"] == "s2w", p["classes"]
assert p["pretrain"]["iterations"] == 3, p["pretrain"]["iterations"]
assert d["iterations"] == 3, d["iterations"]
PY
"$comac" adapt --method source --bench s2w --ckpt "$tmp/pt/source.ckpt" --frames 1 --out "$tmp/a" --threads 1 >/dev/null
if "$comac" adapt --method source --bench s2s --ckpt "$tmp/pt/source.ckpt" --frames 1 --out "$tmp/b" \
    --threads 1 >"$tmp/err.txt" 2>&1; then
  echo "an s2s run on an s2w model was not refused"; exit 1
fi
grep -q "comac pretrain --classes s2s" "$tmp/err.txt" || { echo "the refusal does not name the command:"; cat "$tmp/err.txt"; exit 1; }
echo "ok"
