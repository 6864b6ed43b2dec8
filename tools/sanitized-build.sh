#!/usr/bin/env bash
# Builds build-asan/: every target (tests and libFuzzer targets) under AddressSanitizer + UBSan
# with clang. One build serves tools/test.sh --sanitize and tools/fuzz.sh, so CI compiles the
# sanitized code once; the fuzzers' coverage instrumentation costs the tests little.
#   tools/sanitized-build.sh [targets...]   (no targets: all of them)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
CXX=clang++-14 bash "$root/tools/build.sh" "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DVPOD_SANITIZE=ON -DVPOD_BUILD_FUZZERS=ON -DVPOD_BUILD_TESTS=ON -DVPOD_BUILD_BENCH=OFF \
  -DVPOD_WITH_PCL=OFF ${1:+-- "$@"}
