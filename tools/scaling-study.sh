#!/usr/bin/env bash
# The scaling study of BENCHMARKS.md: detect time against scan size (10k to 1M points) and
# against database size (100 to 10,000 entries), per stage. Builds bench/vpod_scaling_study in
# BUILD_DIR, runs it (many minutes: it builds the default database, then scans and detects at
# every size), and writes into OUT_DIR:
#   scaling.csv   one row per size (bench/scaling/scaling_study.cpp says what each column is)
#   scaling.md    the two Markdown tables BENCHMARKS.md quotes
#   scaling.png   a log-log plot of the stage times against both sizes (needs gnuplot)
#
#   bash tools/scaling-study.sh [BUILD_DIR (build)] [OUT_DIR (BUILD_DIR/scaling)] [THREADS (1)]
#
# Not run by CI. The plot needs gnuplot: `sudo apt-get install gnuplot-nox`; without it the
# script writes the CSV and the tables and says so. VPOD_BENCH_DATABASE=FILE keeps the default
# database between runs (bench/support/detect_setup.hpp).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
out=${2:-$build/scaling}
threads=${3:-1}
mkdir -p "$out"

if [ ! -f "$build/build.ninja" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
ninja -C "$build" vpod_scaling_study
"$build/bench/vpod_scaling_study" "$out/scaling.csv" --threads "$threads" --repeats 3

# Columns: 1 sweep, 2 target, 3 scan_points, 4 segmented_points, 5 db_entries, 6 clusters,
# 7 candidates, 8 threads, 9 cpu_ms, 10 total_ms, 11 segmentation_ms, 12 features_ms,
# 13 world_ms, 14 verification_ms, 15 icp_sum_ms, 16 occlusion_sum_ms, 17 scoring_sum_ms.
table() {  # $1: sweep, $2: heading of the size column, $3: its column
  echo "| $2 | segmented points | clusters | candidates | CPU ms | wall ms | segmentation | features | world | verification (ICP) |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  awk -F, -v sweep="$1" -v size="$3" 'NR > 1 && $1 == sweep {
      printf "| %s | %s | %s | %s | %.0f | %.0f | %.0f | %.1f | %.1f | %.1f (%.1f) |\n",
             $size, $4, $6, $7, $9, $10, $11, $12, $13, $14, $15 }' "$out/scaling.csv"
}
{
  echo "Detect time against scan size (office_05, default database, $threads thread(s), medians of 3):"
  echo
  table scan "scan points" 3
  echo
  echo "Detect time against database size (office_05 default scan, $threads thread(s), medians of 3):"
  echo
  table database "database entries" 5
} > "$out/scaling.md"
echo "wrote $out/scaling.csv and $out/scaling.md"

if ! command -v gnuplot > /dev/null; then
  echo "gnuplot not found (sudo apt-get install gnuplot-nox): no plot"
  exit 0
fi
awk -F, 'NR > 1 && $1 == "scan"' "$out/scaling.csv" > "$out/scan.dat"
awk -F, 'NR > 1 && $1 == "database"' "$out/scaling.csv" > "$out/database.dat"
panel() {  # $1: data file, $2: column of the x axis; the CSV columns above
  local plot="plot \"$1\" using $2:10 with linespoints title \"total (wall)\""
  local column
  for column in "9:total (CPU)" "11:segmentation" "12:features (incl. search)" "13:world structures" \
                "14:verification"; do
    plot+=", \"\" using $2:${column%%:*} with linespoints title \"${column#*:}\""
  done
  echo "$plot"
}
gnuplot <<EOF
set terminal pngcairo size 1200,500 font ",10"
set output "$out/scaling.png"
set datafile separator ","
set multiplot layout 1,2
set logscale xy
set yrange [0.1:*]
set grid
set key top left
set ylabel "milliseconds"
set xlabel "scan points"
set title "detect against scan size ($threads thread(s))"
$(panel "$out/scan.dat" 3)
set xlabel "database entries"
set title "detect against database size ($threads thread(s))"
$(panel "$out/database.dat" 5)
unset multiplot
EOF
rm -f "$out/scan.dat" "$out/database.dat"
echo "wrote $out/scaling.png"
