#!/usr/bin/env bash
# The README's first commands on one checkout, tools/demo.sh then tools/test.sh, then the demo
# again: each script must configure the build folder for its own job whatever the other left in
# its cache, and test.sh's ctest must refuse to find no test. Configures only (seconds): the
# scripts run on a scratch checkout with stand-ins for `cmake --build`, ctest and the demo's vpod.
# Usage: tests/tools/build_scripts_test.sh   (exits non-zero naming what went wrong)
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
fail() { echo "build_scripts_test: $*" >&2; exit 1; }

# The scratch checkout: links to the sources, with tools/ a folder of links so that the scripts
# take the scratch folder for their root and configure scratch/root/build.
root="$scratch/root"
mkdir -p "$root/tools" "$scratch/bin"
for entry in "$src"/*; do
  case $(basename "$entry") in build*|tools) ;; *) ln -s "$entry" "$root/" ;; esac
done
for entry in "$src"/tools/*; do ln -s "$entry" "$root/tools/"; done

log="$scratch/calls.log"
real_cmake=$(command -v cmake)
cat > "$scratch/bin/cmake" <<EOF
#!/usr/bin/env bash
if [ "\${1:-}" = --build ]; then echo "cmake \$*" >> "$log"; exit 0; fi
exec "$real_cmake" "\$@"
EOF
cat > "$scratch/bin/ctest" <<EOF
#!/usr/bin/env bash
echo "ctest \$*" >> "$log"
EOF
mkdir -p "$root/build/tools"
cat > "$root/build/tools/vpod" <<EOF
#!/usr/bin/env bash
echo "vpod \$*" >> "$log"
EOF
chmod +x "$scratch/bin/cmake" "$scratch/bin/ctest" "$root/build/tools/vpod"
export PATH="$scratch/bin:$PATH"

run() {
  : > "$log"
  bash "$root/tools/$1" > "$scratch/$1.out" 2>&1 || { cat "$scratch/$1.out"; fail "tools/$1 failed"; }
}
cached() { grep -q "^$1:BOOL=$2\$" "$root/build/CMakeCache.txt"; }

run demo.sh
grep -q "^vpod detect " "$log" || fail "the demo did not run its detection"
run test.sh
cached VPOD_BUILD_TESTS ON || fail "tools/test.sh after the demo configured build/ without tests"
cached VPOD_BUILD_BENCH ON || fail "tools/test.sh after the demo configured build/ without benchmarks"
grep -q "^ctest .*--no-tests=error" "$log" || fail "tools/test.sh's ctest passes when it finds no test"
grep -q "^cmake --build $root/build -j [0-9]*\$" "$log" || fail "tools/test.sh did not build every target"
run demo.sh
grep -q "^vpod detect " "$log" || fail "the demo after tools/test.sh did not run its detection"
cached VPOD_BUILD_TESTS ON || fail "the demo switched the tests off in the folder tools/test.sh uses"
echo "build_scripts_test: demo.sh and test.sh configure build/ for their own jobs in either order"
