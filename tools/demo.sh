#!/usr/bin/env bash
# The main job on built-in defaults: installs what vpod needs, builds it, and runs the deepest
# pipeline that exists today on a shipped real scan (read it, report it, convert it, read it back).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/install-deps.sh"
bash "$root/tools/build.sh" "$root/build" -DVPOD_BUILD_TESTS=OFF -DVPOD_BUILD_BENCH=OFF
vpod="$root/build/tools/vpod"
scan="$root/data/pcl/cturtle.pcd"
out="$root/build/demo"
mkdir -p "$out"

"$vpod" info "$scan"
"$vpod" convert "$scan" "$out/cturtle.ply"
"$vpod" info "$out/cturtle.ply"
