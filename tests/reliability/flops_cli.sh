#!/usr/bin/env bash
# comac flops through the binary: the embedded preset's two forwards counted on s2s frame 0 and
# the same counts from its checkpoint (they depend on the shapes only); the contraction FLOPs
# are part of the total, the element work a small share of it; --export writes the frame and
# the weights; a bad frame index or benchmark is an error naming it, and no JSON is written.
# (The counts themselves are checked against FlopCounterMode by peers/flops_check.py and
# against a hand count by the Net2DWorkCount test.)
set -euo pipefail
comac=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export COMAC_THREADS=1
"$comac" flops --json "$tmp/preset.json" --export "$tmp/exp" >/dev/null
"$comac" flops --ckpt checkpoints/embedded/source.ckpt --json "$tmp/ckpt.json" >/dev/null
test -s "$tmp/exp/frame.ckpt" && test -s "$tmp/exp/nets.ckpt" || { echo "FAILED: --export wrote no checkpoints"; exit 1; }
python3 - "$tmp" <<'PY'
import json, sys
d = sys.argv[1]
a, b = json.load(open(f"{d}/preset.json")), json.load(open(f"{d}/ckpt.json"))
def check(cond, what):
    if not cond:
        sys.exit("FAILED: " + what)
check(a["preset"] == "embedded" and a["frame"] == 0 and a["points"] > 0, f"header {a}")
for net in ("net2d", "net3d"):
    w = a[net]
    check(0 < w["contraction_flops"] < w["flops"] < 1.1 * w["contraction_flops"], f"{net}: {w}")
    check(w["bytes"] > 0, f"{net}: no bytes")
    check(b[net] == w, f"{net}: the checkpoint's networks count {b[net]}, the preset's {w}")
PY
if "$comac" flops --frame -1 --json "$tmp/bad.json" 2>"$tmp/err"; then echo "FAILED: --frame -1 was taken"; exit 1; fi
grep -q -- "--frame -1 must be >= 0" "$tmp/err" || { cat "$tmp/err"; exit 1; }
if "$comac" flops --bench nope --json "$tmp/bad.json" 2>"$tmp/err"; then echo "FAILED: --bench nope was taken"; exit 1; fi
grep -q "unknown benchmark 'nope'" "$tmp/err" || { cat "$tmp/err"; exit 1; }
test ! -e "$tmp/bad.json" || { echo "FAILED: a refused run wrote its JSON"; exit 1; }
echo "flops cli: ok"
