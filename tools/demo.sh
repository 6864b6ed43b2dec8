#!/usr/bin/env bash
# The main job on built-in defaults: installs what vpod needs, builds it, builds the default model
# database (the furniture library: every builtin chair and table type, a smaller and a larger
# instance of each, and the shipped meshes;
# cached in build/demo), scans an office scene of data/office30 with the synthetic laser, detects
# the furniture in it, and prints the detections against the scene's ground truth. Writes build/demo/detections.json and the coloured cloud
# build/demo/detections.ply (scan grey, clusters pastel, verified chairs orange, tables blue).
# Usage: tools/demo.sh [SCENE.json]   (default: data/office30/office_05.json)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scene=${1:-"$root/data/office30/office_05.json"}
bash "$root/tools/install-deps.sh"
# Only the vpod target, and no test or benchmark option touched: tools/test.sh builds its suite in
# the same folder, before or after.
bash "$root/tools/build.sh" "$root/build" -DVPOD_SANITIZE=OFF -DVPOD_BUILD_FUZZERS=OFF -- vpod
vpod="$root/build/tools/vpod"
out="$root/build/demo"
mkdir -p "$out"

db=$(bash "$root/tools/default-db.sh" "$vpod" "$out")

name=$(basename "$scene" .json)
"$vpod" scan "$scene" --out "$out/$name.pcd"
"$vpod" detect "$out/$name.pcd" --db "$db" --out "$out/detections.json" --cloud-out "$out/detections.ply" \
  --truth "$out/$name.gt.json"
