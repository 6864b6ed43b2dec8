#!/usr/bin/env bash
# PCL's five_people.pcd (a corridor with five people, no furniture) through `vpod detect` with the
# default database and options: nothing may be called a chair or a table. The run must have
# weighed candidates on several kept clusters, so that "no furniture" is a verdict and not an
# empty scan. The database is the demo's (tools/default-db.sh's cache in CACHE_DIR, about two
# minutes to build on 2 cores when it is not there yet).
# Usage: tests/tools/real_scans_default_db_test.sh VPOD_EXE SOURCE_DIR CACHE_DIR
set -euo pipefail
vpod=$1
root=$2
cache=$3
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
fail() { echo "real_scans_default_db_test: $*" >&2; exit 1; }

db=$(bash "$root/tools/default-db.sh" "$vpod" "$cache") || fail "no default database"
"$vpod" detect "$root/data/pcl/five_people.pcd" --db "$db" --frame camera --floor auto \
  --out "$scratch/five_people.json" > "$scratch/out" 2> "$scratch/err" || { cat "$scratch/err"; fail "detect failed"; }
python3 - "$scratch/five_people.json" <<'PY' || fail "five_people.pcd: furniture called where there is none"
import json, sys
detections = json.load(open(sys.argv[1]))["detections"]
weighed = [d for d in detections if d["candidates"] > 0]
furniture = [(d["cluster"], d["class"], d.get("model")) for d in detections if d["class"]]
print(f"five_people.pcd: {len(detections)} kept clusters, {len(weighed)} with candidates, furniture: {furniture}")
assert len(weighed) >= 5, "fewer than five clusters weighed: the check would say nothing"
assert not furniture, furniture
PY
echo "real_scans_default_db_test: no furniture in five_people.pcd"
