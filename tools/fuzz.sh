#!/usr/bin/env bash
# Builds the libFuzzer targets (tools/sanitized-build.sh) and runs each for SECONDS (default 60),
# seeded with the shipped clouds converted to every format vpod writes. The seeds are made with the Release
# build's vpod when tools/test.sh has built one (as in CI), else with this build's.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
bash "$root/tools/install-deps.sh"
# The sanitized build of tools/test.sh --sanitize: after it (as in CI) nothing is recompiled.
bash "$root/tools/sanitized-build.sh" fuzz_pcd fuzz_ply fuzz_scene fuzz_database fuzz_results
build_dir="$root/build-asan"
vpod="$root/build/tools/vpod"
if [ ! -x "$vpod" ]; then
  cmake --build "$build_dir" -j "$(nproc)" --target vpod
  vpod="$build_dir/tools/vpod"
fi

corpus="$build_dir/corpus"
rm -rf "$corpus"
mkdir -p "$corpus/pcd" "$corpus/ply" "$corpus/scene" "$corpus/database" "$corpus/results"
cp "$root"/data/office30/*.json "$root"/data/reference/*.json "$corpus/scene/"
# A one-view database: the smallest valid .vpod to mutate from.
models="$build_dir/fuzz-models"
rm -rf "$models"
"$vpod" acquire --builtin box --out "$models" > /dev/null
python3 - "$models/manifest.json" <<'PY'
import json, sys
manifest = json.load(open(sys.argv[1]))
manifest["scans"] = manifest["scans"][:1]
json.dump(manifest, open(sys.argv[1], "w"))
PY
"$vpod" db build --models "$models" --out "$corpus/database/box.vpod" > /dev/null
# Results lines of two office scenes against that database, one seed file a line.
rm -rf "$build_dir/fuzz-scenes" "$build_dir/fuzz-eval"
mkdir -p "$build_dir/fuzz-scenes"
cp "$root/data/office30/office_01.json" "$root/data/office30/office_02.json" "$build_dir/fuzz-scenes/"
"$vpod" eval --scenes "$build_dir/fuzz-scenes" --db "$corpus/database/box.vpod" --out "$build_dir/fuzz-eval" > /dev/null 2>&1
split -l 1 "$build_dir/fuzz-eval/results.jsonl" "$corpus/results/line-"
for cloud in "$root"/data/pcl/*.pcd; do
  name=$(basename "$cloud" .pcd)
  size=$(stat -c %s "$cloud")
  # Small seeds keep libFuzzer fast; the big scans only contribute their compressed form.
  [ "$size" -lt 200000 ] || continue
  cp "$cloud" "$corpus/pcd/"
  for format in pcd-ascii pcd-binary pcd-compressed; do
    "$vpod" convert "$cloud" "$corpus/pcd/$name.$format.pcd" --format "$format" > /dev/null
  done
  for format in ply ply-ascii; do
    "$vpod" convert "$cloud" "$corpus/ply/$name.$format.ply" --format "$format" > /dev/null
  done
done

export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions="$root/tools/lsan-suppressions.txt":print_suppressions=0
for format in pcd ply scene database results; do
  mkdir -p "$build_dir/findings-$format"
  mkdir -p "$build_dir/fuzz-corpus-$format"
  "$build_dir/tests/fuzz/fuzz_$format" -max_total_time="$seconds" -max_len=262144 -rss_limit_mb=2048 \
    -timeout=10 -print_final_stats=1 -artifact_prefix="$build_dir/findings-$format/" \
    "$build_dir/fuzz-corpus-$format" "$corpus/$format" 2>&1 | tail -n 15
done
