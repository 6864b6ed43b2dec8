#!/usr/bin/env bash
# PCL's Kinect frames (data/pcl/office1.pcd, five_people.pcd) through `vpod detect` and
# `vpod segment` with --frame camera --floor auto: each run completes, reports the floor it
# fitted (office1: sensor 1.340 m above it, tilted 4.62 deg, from an independent fit, see
# tests/engine/scan_frame_test.cpp), and bad input options are refused with exit status 1.
# Detections are recorded in README's "Real scans" section, not asserted here. A one-view box
# database keeps it quick (the default database takes minutes to build).
# Usage: tests/tools/real_scans_test.sh VPOD_EXE DATA_DIR   (exits non-zero naming what went wrong)
set -euo pipefail
vpod=$1
data=$2
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
fail() { echo "real_scans_test: $*" >&2; exit 1; }

"$vpod" acquire --builtin box --out "$scratch/models" > /dev/null
python3 - "$scratch/models/manifest.json" <<'PY'
import json, sys
manifest = json.load(open(sys.argv[1]))
manifest["scans"] = manifest["scans"][:1]
json.dump(manifest, open(sys.argv[1], "w"))
PY
"$vpod" db build --models "$scratch/models" --out "$scratch/box.vpod" > /dev/null

# check_floor JSON MIN_SENSOR_HEIGHT MAX_SENSOR_HEIGHT MIN_TILT MAX_TILT
check_floor() {
  python3 - "$@" <<'PY' || fail "$1: the floor fit is not as expected"
import json, sys
path, low, high, tilt_low, tilt_high = sys.argv[1], *map(float, sys.argv[2:])
floor = json.load(open(path))["input"]["floor"]
print(f"{path}: {floor}")
assert floor["mode"] == "auto" and floor["found"], floor
assert low <= floor["sensor_height_m"] <= high, floor
assert tilt_low <= floor["tilt_deg"] <= tilt_high, floor
assert floor["inliers"] > 1000, floor
PY
}

for scan in office1 five_people; do
  "$vpod" detect "$data/pcl/$scan.pcd" --db "$scratch/box.vpod" --frame camera --floor auto \
    --out "$scratch/$scan.json" > "$scratch/$scan.out" 2> "$scratch/$scan.err" ||
    { cat "$scratch/$scan.err"; fail "detect on $scan.pcd failed"; }
  grep -q "^floor at z = " "$scratch/$scan.out" || { cat "$scratch/$scan.out"; fail "detect on $scan did not print its floor"; }
  ! grep -q "found no floor\|not near z = 0" "$scratch/$scan.err" || { cat "$scratch/$scan.err"; fail "detect on $scan warned about its floor"; }
done
check_floor "$scratch/office1.json" 1.320 1.360 3.62 5.62
# five_people: a corridor, the camera about 1.27-1.29 m up and pitched 4.5-4.9 deg down (a floor patch picked on
# its image gives 1.270 m and 4.50 deg).
check_floor "$scratch/five_people.json" 1.25 1.33 3.5 6.0

"$vpod" segment "$data/pcl/office1.pcd" --frame camera --floor auto --out-json "$scratch/segments.json" > /dev/null ||
  fail "segment on office1.pcd failed"
check_floor "$scratch/segments.json" 1.320 1.360 3.62 5.62

# Without --floor auto, the camera frame puts office1's floor 1.33 m below z = 0: today's warning.
"$vpod" detect "$data/pcl/office1.pcd" --db "$scratch/box.vpod" --frame camera --out "$scratch/plain.json" \
  > /dev/null 2> "$scratch/plain.err" || fail "detect without --floor failed"
grep -q "not near z = 0" "$scratch/plain.err" || { cat "$scratch/plain.err"; fail "no warning for a floor away from z = 0"; }

refused() {  # refused WHAT-THE-MESSAGE-NAMES ARGUMENTS...
  local name=$1
  shift
  local status=0
  "$vpod" detect "$data/pcl/office1.pcd" --db "$scratch/box.vpod" --out "$scratch/refused.json" "$@" \
    > /dev/null 2> "$scratch/refused.err" || status=$?
  [ "$status" = 1 ] || fail "detect $* exited with $status, not 1"
  grep -q -- "$name" "$scratch/refused.err" || { cat "$scratch/refused.err"; fail "detect $* did not name $name"; }
  [ ! -e "$scratch/refused.json" ] || fail "detect $* wrote its output"
}
refused --crop --crop 1,1,1,0,0,0
refused --crop --crop 0,0,0,1,1
refused --crop --crop 0,0,nan,1,1,1
refused --min-range --min-range nan
refused --min-range --min-range -1
refused --floor-z --floor auto --floor-z 0
refused --floor --floor manual
refused --up --up w
refused --up --frame camera --up x
echo "real_scans_test: office1 and five_people run with --frame camera --floor auto; bad input options refused"
