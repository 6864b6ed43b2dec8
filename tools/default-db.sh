#!/usr/bin/env bash
# Prints the path of a default model database in OUT_DIR, building it first unless a copy made
# by the same program from the same objects with the same options is there (the library takes
# 1008 scans to acquire; a stale database would still load, and mislead). Progress goes to stderr.
# Usage: tools/default-db.sh VPOD OUT_DIR [db build options, e.g. --reference or --types a,b]
#   no options: the furniture library (data/library), the shipped default
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vpod=$1
out=$2
shift 2
mkdir -p "$out"
# Every input of either object set: the specs, the meshes they read, the program and the options.
stamp=$( (cat "$vpod" "$root"/data/library/*.json "$root"/data/reference/*.json "$root"/data/meshes/*; echo "$*") |
  sha256sum | cut -c1-16)
db="$out/default-$stamp.vpod"
if "$vpod" db info "$db" > /dev/null 2>&1; then
  echo "model database: $db (cached)" >&2
else
  "$vpod" db build --default "$@" --out "$db" >&2
fi
echo "$db"
