#!/usr/bin/env bash
# comac soak with the guards beyond the paper (--reset-every, --drift-guard): a short soak
# (30 frames, warm-up 10, windows of 10) of the embedded checkpoint.
#   - Source reset every 7 frames gives Source's windows bit for bit (a reset rebuilds the
#     never-adapting model it already is) and passes the allocation check.
#   - CoMAC reset every 15: the first window (before any reset) is plain CoMAC's to the bit,
#     the last (after one) is not; resets after frames 15 and 30; the steady loop still
#     allocates nothing (the rebuilds' allocations are counted apart, and are not zero).
#   - The drift guard 5:0.02 checks frames 1, 6, ..., 26 and, without a reset, changes no bit.
#   The exit status (which includes the ms/frame check, timing on a shared host) is not the test:
#   the JSON's memory and allocation figures are.
#   - --plot draws the windows of several results (PNG + CSV) and refuses a result without them.
#   - comac adapt --drift-guard draws the guard's per-frame signals (<name>_<method>_drift.png).
set -euo pipefail
comac=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ckpt=checkpoints/embedded/source.ckpt
# One thread: at two, which thread first touches a rebuilt method's scratch varies run to run.
short=(--ckpt "$ckpt" --frames 30 --warmup 10 --window 10 --threads 1)
"$comac" soak "${short[@]}" --method source --json "$tmp/src.json" >/dev/null || true
"$comac" soak "${short[@]}" --method source --reset-every 7 --json "$tmp/src_r7.json" >/dev/null || true
"$comac" soak "${short[@]}" --json "$tmp/comac.json" >/dev/null || true
"$comac" soak "${short[@]}" --reset-every 15 --json "$tmp/comac_r15.json" >/dev/null || true
"$comac" soak "${short[@]}" --drift-guard 5:0.02 --json "$tmp/comac_dg.json" >/dev/null || true
python3 - "$tmp" <<'PY'
import json, sys
d = sys.argv[1]
r = {n: json.load(open(f"{d}/{n}.json")) for n in ["src", "src_r7", "comac", "comac_r15", "comac_dg"]}
def check(cond, what):
    if not cond:
        sys.exit("FAILED: " + what)
for n, v in r.items():
    check(v["operator_new_after_warmup"] == 0 and v["storage_blocks_after_warmup"] == 0 and v["rss_growth"] < 0.01,
          f"{n}: the steady loop allocated or grew: {v['operator_new_after_warmup']} new, "
          f"{v['storage_blocks_after_warmup']} blocks (frames {v['frames_taking_new_blocks']}), RSS {v['rss_growth']}")
    check(len(v["xm_miou_windows"]) == 3 and v["window"] == 10, f"{n}: windows {v['xm_miou_windows']}")
    check(v["xm_miou_running"][-1] == v["xm_miou"], f"{n}: the last running mIoU is not the run's")
check(r["src_r7"]["resets"] == [7, 14, 21, 28], f"source resets {r['src_r7']['resets']}")
check(r["src_r7"]["xm_miou_windows"] == r["src"]["xm_miou_windows"], "source reset changed its windows")
check(r["src"]["resets"] == [] and r["src"]["reset_every"] == 0, "a plain soak reset")
c, c15 = r["comac"], r["comac_r15"]
check(c15["resets"] == [15, 30], f"comac resets {c15['resets']}")
check(c15["xm_miou_windows"][0] == c["xm_miou_windows"][0], "the window before the reset differs")
check(c15["xm_miou_windows"][2] != c["xm_miou_windows"][2], "the window after the reset is plain CoMAC's")
check(c15["operator_new_after_warmup"] == 0 and c15["operator_new_in_resets"] > 0,
      f"allocations: loop {c15['operator_new_after_warmup']}, resets {c15['operator_new_in_resets']}")
dg = r["comac_dg"]
check([k[0] for k in dg["drift_checks"]] == [1, 6, 11, 16, 21, 26], f"checks at {[k[0] for k in dg['drift_checks']]}")
check(dg["resets"] == [] and dg["xm_miou_windows"] == c["xm_miou_windows"], "the watching guard changed the run")
check(all(0 <= k[1] <= 1 for k in dg["drift_checks"]), "an agreement outside [0, 1]")
PY
"$comac" soak --plot "$tmp/src.json" CoMAC="$tmp/comac.json" "$tmp/comac_r15.json" --png "$tmp/plot/soak.png" >/dev/null
test -s "$tmp/plot/soak.png"
[ "$(head -1 "$tmp/plot/soak.csv")" = "frames_to,source,CoMAC,comac + reset every 15" ] || { head -1 "$tmp/plot/soak.csv"; exit 1; }
[ "$(wc -l < "$tmp/plot/soak.csv")" = 4 ]
echo '{"method": "comac", "xm_miou": 20}' > "$tmp/old.json"
if "$comac" soak --plot "$tmp/old.json" --png "$tmp/x.png" 2> "$tmp/err"; then echo "an old result was drawn"; exit 1; fi
grep -q "old.json has no per-window mIoU" "$tmp/err" || { cat "$tmp/err"; exit 1; }
if "$comac" soak "${short[@]}" --drift-guard 5 2> "$tmp/err"; then echo "--drift-guard 5 was taken"; exit 1; fi
grep -q "expected EVERY:DROP" "$tmp/err" || { cat "$tmp/err"; exit 1; }
# comac adapt draws the watching guard's signals (frame mIoU, agreement EMA, confidence).
"$comac" adapt --method comac --bench s2s --ckpt "$ckpt" --frames 2 --drift-guard 1:0.99 --out "$tmp/adapt" --name dg \
  --threads 1 >/dev/null
test -s "$tmp/adapt/dg_comac_drift.png" || { echo "comac adapt --drift-guard wrote no signals picture"; exit 1; }
echo "soak guards: ok"
