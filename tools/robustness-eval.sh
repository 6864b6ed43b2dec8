#!/usr/bin/env bash
# The robustness benchmark: the default model database evaluated on the 30 office scenes scanned
# by each sensor profile and height, one `vpod eval` per setting, gathered into one table
# (robustness.md and robustness.csv in OUT_DIR). The default database is acquired with the default
# sensor, so each row shows what a sensor unlike the database's costs; each other setting is
# evaluated again with the library acquired by its own sensor and height (`db build --default
# --sensor P --sensor-height H`, the "matched" rows), which is what a user of that sensor builds.
# A benchmark, not a test: about a minute per evaluation and per database on 2 cores.
# Usage: tools/robustness-eval.sh [BUILD_DIR] [OUT_DIR] [SCENES_DIR] [THREADS] [EVAL OPTION...]
#   (defaults: build, BUILD_DIR/robustness, data/office30, 0 = all cores); further arguments go
#   to every `vpod eval`, e.g. --ranking vfh for the paper's retrieval as a baseline
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-"$root/build"}
out=${2:-"$build/robustness"}
scenes=${3:-"$root/data/office30"}
threads=${4:-0}
eval_options=("${@:5}")
vpod="$build/tools/vpod"
[ -x "$vpod" ] || bash "$root/tools/build.sh" "$build" -DVPOD_BUILD_TESTS=OFF -DVPOD_BUILD_BENCH=OFF
mkdir -p "$out"

db=$(bash "$root/tools/default-db.sh" "$vpod" "$out")

# name, profile, sensor height in metres ("-": the profile's own), and "default" for the default
# database's own sensor (no matched row)
settings=(
  "ptu-hokuyo-1.50 ptu-hokuyo 1.5 default"
  "ptu-hokuyo-1.27 ptu-hokuyo 1.27"
  "ptu-hokuyo-1.00 ptu-hokuyo 1.0"
  "sparse-360 sparse-360 -"
  "kinect kinect -"
)
runs=()
for setting in "${settings[@]}"; do
  read -r name profile height own <<< "$setting"
  [ "$height" = "-" ] && height=""
  sensor=(--sensor "$profile" ${height:+--sensor-height "$height"})
  echo "== $name" >&2
  "$vpod" eval --scenes "$scenes" --db "$db" --out "$out/$name" --threads "$threads" --overwrite \
    "${sensor[@]}" "${eval_options[@]}" > "$out/$name.log"
  runs+=("$name default")
  [ "${own:-}" = "default" ] && continue
  echo "== $name, the library acquired with this sensor" >&2
  matched_db=$(bash "$root/tools/default-db.sh" "$vpod" "$out/databases" "${sensor[@]}")
  "$vpod" eval --scenes "$scenes" --db "$matched_db" --out "$out/$name-matched" --threads "$threads" --overwrite \
    "${sensor[@]}" "${eval_options[@]}" > "$out/$name-matched.log"
  runs+=("$name-matched matched")
done

python3 - "$out" "$db" "$scenes" "${runs[@]}" <<'PY'
import csv, json, sys
out, db, scenes, runs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
rows = []
for run in runs:
    folder, database = run.split()
    summary = json.load(open(f"{out}/{folder}/summary.json"))
    rows.append((folder.removesuffix("-matched"), database, summary))

def percent(rate):
    return "n/a" if rate is None else f"{100 * rate:.1f} %"

header = ["setting", "database", "objects found (two-way)", "objects found (one-way)", "false furniture per scan (two-way)",
          "chairs found", "tables found", "seen / total", "cluster TPR two-way", "FPR there", "candidate recall@8",
          "candidate recall@32"]
table = []
for name, database, s in rows:
    two, one = s["objects"]["vpod_two_way"], s["objects"]["vpod"]
    m = s["methods"]["vpod_two_way"]
    recall_at = s["candidate_recall"]["at"]
    per_scan = two["false_furniture_per_scan"]
    table.append([name, database,
                  f'{two["found"]} ({percent(two["recall"])})',
                  f'{one["found"]} ({percent(one["recall"])})',
                  "n/a" if per_scan is None else f'{per_scan:.2f} ({two["false_furniture"]})',
                  f'{two["by_class"]["chair"]["found"]} / {two["by_class"]["chair"]["seen"]}',
                  f'{two["by_class"]["table"]["found"]} / {two["by_class"]["table"]["seen"]}',
                  f'{two["seen"]} / {two["total"]}',
                  percent(m["best_tpr"]), percent(m["fpr_at_best_tpr"]),
                  percent(recall_at["8"]), percent(recall_at["32"])])
with open(f"{out}/robustness.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(header)
    w.writerows(table)
lines = [f"Default database `{db}` (matched: the library acquired with the row's sensor), scenes `{scenes}`.", "",
         "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
lines += ["| " + " | ".join(r) + " |" for r in table]
open(f"{out}/robustness.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
