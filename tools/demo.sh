#!/usr/bin/env bash
# The main job on built-in defaults: installs what vpod needs, builds it, and runs the deepest
# pipeline that exists today on shipped real scans (read, report, convert, read back; VFH of an object).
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
# The descriptor stage on a real object scan (a milk carton): PCA normals, then the 308-bin VFH.
"$vpod" vfh "$root/data/pcl/milk.pcd" --normal-k 10 --out "$out/milk_vfh.csv"
awk -F, '{ for (i = 1; i <= NF; ++i) { if ($i != 0) ++nonzero; if (i > 180) viewpoint += $i }
          printf "VFH: %d bins, %d non-zero, viewpoint block sums to %.3f\n", NF, nonzero, viewpoint }' "$out/milk_vfh.csv"
