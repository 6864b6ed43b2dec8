#!/usr/bin/env bash
# The paper's ROC experiment (V, Fig. 7) on data/office30: builds the default model database
# (the furniture library; cached beside the results while the program and the library are
# unchanged; extra arguments after THREADS go to db build, e.g. --reference for the paper's
# two objects), runs `vpod eval` over the 30 scene files (each scanned in memory
# by the synthetic laser) and prints summary.json. A benchmark, not a test: minutes on 2 cores.
# Usage: tools/office30-eval.sh [BUILD_DIR] [OUT_DIR] [THREADS] [db build options...]
#   (defaults: build, BUILD_DIR/office30-eval, 0 = all cores)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-"$root/build"}
out=${2:-"$build/office30-eval"}
threads=${3:-0}
shift $(($# < 3 ? $# : 3))
vpod="$build/tools/vpod"
[ -x "$vpod" ] || bash "$root/tools/build.sh" "$build" -DVPOD_BUILD_TESTS=OFF -DVPOD_BUILD_BENCH=OFF
mkdir -p "$out"

db=$(bash "$root/tools/default-db.sh" "$vpod" "$out" "$@")

status=0
/usr/bin/time -f "eval: %e s wall, %M KB peak memory" \
  "$vpod" eval --scenes "$root/data/office30" --db "$db" --out "$out" --threads "$threads" --overwrite || status=$?
cat "$out/summary.json"
echo "report: $out/report.md, figure: $out/roc.svg"
exit "$status"
