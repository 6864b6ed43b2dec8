#!/usr/bin/env bash
# Prints the path of a default model database in OUT_DIR, building it first unless a copy made
# by the same program from the same objects with the same options is there (the library takes
# 1008 scans to acquire; a stale database would still load, and mislead). Progress goes to stderr.
# Usage: tools/default-db.sh VPOD OUT_DIR [db build options, e.g. --reference or --types a,b]
#   no options: the furniture library and its variants (data/library, data/library-variants), the shipped default
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
vpod=$1
out=$2
shift 2
mkdir -p "$out"
# Every input of the object set: the specs, the meshes they read, the program and the options; with
# --objects DIR also every file in DIR (a spec there may read a mesh elsewhere: keep such meshes in DIR).
inputs=("$vpod" "$root"/data/library/*.json "$root"/data/library-variants/*.json "$root"/data/reference/*.json
  "$root"/data/meshes/*)
args=("$@")
for ((i = 0; i < ${#args[@]}; ++i)); do
  case ${args[i]} in
    --objects) [ $((i + 1)) -lt ${#args[@]} ] && [ -d "${args[i + 1]}" ] && inputs+=("${args[i + 1]}"/*) ;;
    --objects=*) [ -d "${args[i]#--objects=}" ] && inputs+=("${args[i]#--objects=}"/*) ;;
  esac
done
stamp=$( (for f in "${inputs[@]}"; do [ -f "$f" ] && cat "$f"; done; echo "$*") | sha256sum | cut -c1-16)
db="$out/default-$stamp.vpod"
if "$vpod" db info "$db" > /dev/null 2>&1; then
  echo "model database: $db (cached)" >&2
else
  "$vpod" db build --default "$@" --out "$db" >&2
fi
echo "$db"
