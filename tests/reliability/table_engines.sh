#!/usr/bin/env bash
# comac table through outside engines: a tiny table (Source and CoMAC, two frames a sequence,
# with CoMAC's reversed row) is planned, run through GNU parallel with 2 jobs and collected;
# it must equal the table comac table --jobs 2 writes (its own runner), bit for bit in every
# score and plot, and its scores must equal one comac adapt process running both methods.
# Then: a run killed halfway and rerun (with a copy of a result in a second folder) counts
# once; results of another commit are refused unless --allow-mixed; and the Slurm array
# script, with no Slurm here, runs once per task index with SLURM_ARRAY_TASK_ID set.
set -euo pipefail
comac=$1 here=$2
. "$here/tiny_table_env.sh"
command -v parallel >/dev/null || { echo "GNU parallel is not installed (scripts/install-deps.sh)"; exit 1; }
ms() { date +%s%3N; }
t=(--preset "$here/tiny_preset.json" --bench s2s --ckpt-s2s pt/source.ckpt --methods source,comac --frames 2)

start=$(ms)
"$comac" table "${t[@]}" --jobs 2 --out inproc >inproc.log
inproc_ms=$(( $(ms) - start ))

# 1. GNU parallel, 2 jobs, then collect.
"$comac" table "${t[@]}" --out par --plan par.plan --comac "$comac" >/dev/null
lines=$(wc -l <par.plan)
[ "$lines" -eq 3 ] || { echo "the plan has $lines lines, expected 3 (Source, CoMAC, CoMAC rev)"; exit 1; }
start=$(ms)
parallel -j 2 <par.plan >par.log 2>&1
parallel_ms=$(( $(ms) - start ))
"$comac" table "${t[@]}" --out par --collect par/runs >collect.log
python3 "$here/compare_tables.py" inproc par
echo "in-process table ${inproc_ms} ms; plan through parallel -j 2 ${parallel_ms} ms (plus the collect)"

# The same scores from one process adapting with both methods, with no plan or collect.
"$comac" adapt --method source,comac --ckpt pt/source.ckpt --frames 2 --out direct >/dev/null
python3 - direct/s2s.json par/results.json <<'PY'
import json, sys
direct = {r["method"]: r for r in json.load(open(sys.argv[1]))["results"]}
table = {row["method"]: row for row in json.load(open(sys.argv[2]))["s2s"]}
for method, label in (("source", "Source"), ("comac", "CoMAC")):
    want = {s["name"]: s["xm"]["miou"] for s in direct[method]["sequences"]}
    if table[label]["miou"] != want or table[label]["avg"] != direct[method]["average_miou"]["xm"]:
        sys.exit(f"{label}: the collected table differs from comac adapt --method source,comac")
print("collected scores equal those of one comac adapt process")
PY

# 2. A run killed halfway (SIGKILL once it has reached the sixth of twelve sequences), then the
#    plan rerun: only the missing line runs again, and a copy of a result in a second folder
#    is counted once.
"$comac" table "${t[@]}" --out kill --plan kill.plan --comac "$comac" >/dev/null
victim=$(grep -n -- '--method comac' kill.plan | grep -v -- '--reverse' | cut -d: -f1)
sed -n "${victim}p" kill.plan >victim.sh
: >victim.log
bash -c "exec $(cat victim.sh)" >victim.log 2>&1 &  # exec: the pid is comac's own
pid=$!
for _ in $(seq 1 3000); do grep -q "02-Night" victim.log && break; sleep 0.02; done
grep -q "02-Night" victim.log || { echo "the run never reached its sixth sequence"; exit 1; }
kill -KILL "$pid"
wait "$pid" 2>/dev/null || true
grep -q "05-Rain done" victim.log && { echo "the run finished before it was killed"; exit 1; }
sed "${victim}d" kill.plan | parallel -j 2 >/dev/null 2>&1
if "$comac" table "${t[@]}" --out kill --collect kill/runs --comac "$comac" >kill-collect.log; then
  echo "collect succeeded although a run was killed"; exit 1
fi
grep -q "line $victim: s2s_comac_seed1_stream1" kill-collect.log || { echo "the killed run is not listed as missing"; exit 1; }
cmp -s kill/missing.plan victim.sh || { echo "kill/missing.plan is not the killed run's line"; exit 1; }
parallel -j 2 <kill.plan >rerun.log 2>&1
skipped=$(grep -c "exists already" rerun.log || true)
[ "$skipped" -eq 2 ] || { echo "the rerun of the plan ran $((3 - skipped)) lines, expected only the killed one"; exit 1; }
mkdir copy && cp kill/runs/s2s_source_*.json copy/
"$comac" table "${t[@]}" --out kill --collect kill/runs copy >kill-collect.log
grep -q "counted once" kill-collect.log || { echo "the copy in a second folder was not reported as counted once"; exit 1; }
[ ! -e kill/missing.plan ] || { echo "kill/missing.plan left behind after a complete collect"; exit 1; }
python3 "$here/compare_tables.py" inproc kill

# 3. Another commit: results a build of another commit wrote (their "commit", which is the
#    commit the binary was built from) are refused, naming the file and the field, unless
#    --allow-mixed, which the table then says.
mkdir other && cp -r par/runs other/
python3 - other/runs/s2s_comac_seed1_stream1_*.json <<'PY'
import json, sys
for f in sys.argv[1:]:
    d = json.load(open(f))
    d["commit"] = "0123456789abcdef0123456789abcdef01234567"
    json.dump(d, open(f, "w"))
PY
if "$comac" table "${t[@]}" --out mixed --collect other/runs >mixed.log 2>&1; then
  echo "results of another commit were collected without --allow-mixed"; exit 1
fi
grep -q "other/runs/s2s_comac_seed1_stream1_[0-9a-f]*\.json: commit is \"0123456789abcdef" mixed.log ||
  { echo "the refusal does not name the file and the field:"; cat mixed.log; exit 1; }
"$comac" table "${t[@]}" --out mixed --collect other/runs --allow-mixed >/dev/null
grep -q "Mixed results" mixed/README.md || { echo "the --allow-mixed table does not say so"; exit 1; }
python3 "$here/compare_tables.py" inproc mixed

# 4. Slurm: the array script's task body once per index (no Slurm daemons here).
python3 - "$here/tiny_preset.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["task"] = {"threads": 1, "memory_mb": 300}
json.dump(p, open("tiny_task.json", "w"))
PY
t[1]=tiny_task.json
"$comac" table "${t[@]}" --out slurm --slurm slurm.sbatch --comac "$comac" >/dev/null
lines=$(wc -l <slurm.plan)
for want in "--array=0-$((lines - 1))" "--cpus-per-task=1" "--mem=300M"; do
  grep -q -- "^#SBATCH $want\$" slurm.sbatch || { echo "slurm.sbatch lacks '#SBATCH $want'"; cat slurm.sbatch; exit 1; }
done
for i in $(seq 0 $((lines - 1))); do SLURM_ARRAY_TASK_ID=$i SLURM_CPUS_PER_TASK=1 bash slurm.sbatch >/dev/null; done
if SLURM_ARRAY_TASK_ID=$lines bash slurm.sbatch >/dev/null 2>&1; then echo "a task past the plan succeeded"; exit 1; fi
"$comac" table "${t[@]}" --out slurm --collect slurm/runs >/dev/null
python3 "$here/compare_tables.py" inproc slurm
echo "table engines: parallel, kill and rerun, copies, mixed commits and the Slurm array task bodies agree"
