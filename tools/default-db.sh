#!/usr/bin/env bash
# Prints the path of the default model database in OUT_DIR, building it first unless a copy made
# by the same program from the same reference objects is there (the database takes 224 scans
# to acquire; a stale one would still load, and mislead). Progress goes to stderr.
# Usage: tools/default-db.sh VPOD OUT_DIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vpod=$1
out=$2
mkdir -p "$out"
stamp=$(cat "$vpod" "$root"/data/reference/*.json | sha256sum | cut -c1-16)
db="$out/default-$stamp.vpod"
if "$vpod" db info "$db" > /dev/null 2>&1; then
  echo "model database: $db (cached)" >&2
else
  "$vpod" db build --default --out "$db" >&2
fi
echo "$db"
