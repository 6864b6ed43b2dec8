#!/usr/bin/env bash
# tools/default-db.sh with --objects DIR: the database is rebuilt when a spec in DIR changes, and
# found cached when nothing did, so a stale database never stands in for the objects asked for.
# Usage: tests/tools/default_db_test.sh VPOD_EXE SOURCE_DIR   (exits non-zero naming what went wrong)
set -euo pipefail
vpod=$1
root=$2
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
fail() { echo "default_db_test: $*" >&2; exit 1; }

mkdir "$scratch/objects"
cp "$root/data/library/stool.json" "$scratch/objects/"
first=$(bash "$root/tools/default-db.sh" "$vpod" "$scratch/out" --objects "$scratch/objects" 2> /dev/null)
"$vpod" db info "$first" | grep -q "chair" || fail "the first database holds no chair"

again=$(bash "$root/tools/default-db.sh" "$vpod" "$scratch/out" --objects "$scratch/objects" 2> "$scratch/again.err")
[ "$again" = "$first" ] || fail "the same objects gave another database: $again, not $first"
grep -q "(cached)" "$scratch/again.err" || { cat "$scratch/again.err"; fail "the same objects were built again"; }

sed -i 's/"chair"/"table"/' "$scratch/objects/stool.json"
changed=$(bash "$root/tools/default-db.sh" "$vpod" "$scratch/out" --objects "$scratch/objects" 2> /dev/null)
[ "$changed" != "$first" ] || fail "a changed spec in --objects reused $first"
"$vpod" db info "$changed" | grep -q "table" || fail "the rebuilt database does not hold the changed spec's class"
echo "default_db_test: an --objects folder's specs are part of the database's stamp"
