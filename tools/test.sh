#!/usr/bin/env bash
# Installs what vpod needs, builds it with tests, and runs the whole test suite with ctest.
#   tools/test.sh              Release build in build/ (PCL oracle tests when PCL is installed)
#   tools/test.sh --sanitize   the same suite under AddressSanitizer + UBSan, in build-asan/
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/install-deps.sh"

if [ "${1:-}" = "--sanitize" ]; then
  build_dir="$root/build-asan"
  bash "$root/tools/build.sh" "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVPOD_SANITIZE=ON \
    -DVPOD_BUILD_BENCH=OFF -DVPOD_WITH_PCL=OFF
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    LSAN_OPTIONS=suppressions="$root/tools/lsan-suppressions.txt":print_suppressions=0
else
  build_dir="$root/build"
  bash "$root/tools/build.sh" "$build_dir"
fi
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)"
