#!/usr/bin/env bash
# Builds build-asan/: every target (tests and libFuzzer targets) under AddressSanitizer + UBSan
# with clang. One build serves tools/test.sh --sanitize and tools/fuzz.sh, so CI compiles the
# sanitized code once; the fuzzers' coverage instrumentation costs the tests little. Line tables
# only, not full debug info: the sanitizers' reports keep their file:line frames, and the build
# compiles about a fifth faster (kernels/src/icp.cpp: 24.5 s against 30.8 s with -g).
#   tools/sanitized-build.sh [targets...]   (no targets: all of them)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
CXX=clang++-14 bash "$root/tools/build.sh" "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO='-O2 -gline-tables-only -DNDEBUG' \
  -DVPOD_SANITIZE=ON -DVPOD_BUILD_FUZZERS=ON -DVPOD_BUILD_TESTS=ON -DVPOD_BUILD_BENCH=OFF \
  -DVPOD_WITH_PCL=OFF ${1:+-- "$@"}
