#!/usr/bin/env bash
# comac table --seeds: every row runs once per seed and its cells show mean ± standard
# deviation, recomputed here from the run files themselves; a column's best is bold only where
# it beats every other row by more than the two deviations added. The seed-1 runs are the very
# runs of a table without seeds (same plan lines), the method's seed leaves the Source rows
# alone, and the stream's seed (--seed-of stream) changes the scenes.
set -euo pipefail
comac=$1 here=$2
. "$here/tiny_table_env.sh"
t=(--preset "$here/tiny_preset.json" --bench s2s --ckpt-s2s pt/source.ckpt --methods source,comac --frames 2 --no-rev)

"$comac" table "${t[@]}" --out one --plan one.plan >/dev/null
"$comac" table "${t[@]}" --out seeds --plan seeds.plan --seeds 1,2,3 >/dev/null
[ "$(wc -l <seeds.plan)" -eq 6 ] || { echo "--seeds 1,2,3 over two rows planned $(wc -l <seeds.plan) runs"; exit 1; }
# The first seed's lines are the plan without seeds (but for the folder the results go to).
cmp -s <(head -2 seeds.plan | sed 's#seeds/runs#one/runs#') one.plan ||
  { echo "the seed-1 runs of --seeds 1,2,3 differ from the runs of a table without seeds"; exit 1; }

"$comac" table "${t[@]}" --out seeds --seeds 1,2,3 --jobs 2 >/dev/null
"$comac" table "${t[@]}" --out stream --seeds 1,2 --seed-of stream --methods source --jobs 2 >/dev/null
python3 - <<'PY'
import glob, json, math, statistics, sys

def runs(folder):
    by_label = {}
    for f in sorted(glob.glob(f"{folder}/runs/*.json")):
        d = json.load(open(f))
        by_label.setdefault(d["label"], []).append(d)
    return by_label

def check(folder, names):
    table = {row["method"]: row for row in json.load(open(f"{folder}/results.json"))["s2s"]}
    md = {line.split("|")[1].strip(): [c.strip() for c in line.strip().strip("|").split("|")]
          for line in open(f"{folder}/README.md", encoding="utf-8") if line.startswith("| ") and "---" not in line}
    cols = None
    means, sds = {}, {}
    for label, docs in runs(folder).items():
        name = names[label]
        seqs = [[s["xm"]["miou"] for s in d["results"][0]["sequences"]] for d in docs]
        avgs = [d["results"][0]["average_miou"]["xm"] for d in docs]
        cols = [s["name"] for s in docs[0]["results"][0]["sequences"]]
        m = [statistics.fmean(v) for v in zip(*seqs)] + [statistics.fmean(avgs)]
        s = [statistics.stdev(v) for v in zip(*seqs)] + [statistics.stdev(avgs)]
        row = table[name]
        got_m = [row["miou"][c] for c in cols] + [row["avg"]]
        got_s = [row["miou_std"][c] for c in cols] + [row["avg_std"]]
        if row["n"] != len(docs) or any(not math.isclose(a, b, rel_tol=1e-8, abs_tol=1e-12)  # JSON keeps 9 digits
                                        for a, b in zip(got_m + got_s, m + s)):
            sys.exit(f"{folder} {name}: mean / std differ from the {len(docs)} run files: {got_m + got_s} vs {m + s}, n {row['n']}")
        cells = md[name][2:2 + len(cols) + 1]
        plain = [c.strip("*") for c in cells]
        want = [f"{a:.1f} ± {b:.1f}" for a, b in zip(m, s)]
        if plain != want:
            sys.exit(f"{folder} {name}: cells {plain} instead of {want}")
        means[name], sds[name] = m, s
    for c in range(len(cols) + 1):  # bold: the best mean, clear of every other by both spreads
        best = max(means, key=lambda n: means[n][c])
        clear = len(means) > 1 and all(means[best][c] - means[n][c] > sds[best][c] + sds[n][c]
                                       for n in means if n != best)
        for n in means:
            bold = md[n][2 + c].startswith("**")
            if bold != (clear and n == best):
                sys.exit(f"{folder} {n}: column {c} bold is {bold}, expected {clear and n == best}")
    return means, sds

means, sds = check("seeds", {"source": "Source", "comac": "CoMAC"})
if any(sds["Source"]):
    sys.exit("the methods' seed changed the Source row, which draws nothing")
if not any(sds["CoMAC"]):
    sys.exit("three seeds of CoMAC gave the same scores")
_, sds = check("stream", {"source": "Source"})
if not any(sds["Source"]):
    sys.exit("--seed-of stream left the scenes alone")
print("seeds: means, standard deviations and bold cells agree with the run files")
PY
