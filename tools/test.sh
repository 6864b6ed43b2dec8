#!/usr/bin/env bash
# Installs what vpod needs, builds it with tests, and runs the whole test suite with ctest.
#   tools/test.sh              Release build in build/ (PCL oracle tests when PCL is installed)
#   tools/test.sh --sanitize   the suite under AddressSanitizer + UBSan, in build-asan/, built with
#                              clang so that tools/fuzz.sh fuzzes from the same build. It leaves out
#                              the end-to-end and brute-force tests that run 14-40 s each there
#                              (5x their Release time, half the sanitized run) and whose every
#                              stage a lighter sanitized test already runs; the Release run keeps them.
# Every option the suite depends on is passed, not left to the cache: the demo, another script or
# a hand-run cmake may have configured the same folder otherwise. ctest fails if it finds no test.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/install-deps.sh"

if [ "${1:-}" = "--sanitize" ]; then
  build_dir="$root/build-asan"
  bash "$root/tools/sanitized-build.sh"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    LSAN_OPTIONS=suppressions="$root/tools/lsan-suppressions.txt":print_suppressions=0
  heavy_tests=(
    tools_real_scans
    tools_real_scans_default_db
    tools_default_db
    VpodCli.SynthOfficeIsDeterministicForASeed
    VpodCli.AcquireWrites112LabelledViewsAndAManifest
    DbCommand.DefaultBuildsTheChosenLibraryObjectsAndRecordsItsSensor
    GeneratedScene.AgreesWithTheBruteForceConeOnMoreThan99Percent
    RadiusOutlierRemoval.AgreesWithTheDefinitionOnDenseSparseAndWideClouds
    RandomOffice.HidesMoreThanHalfOfSomeFurnitureAndPushesChairsUnderTables
    DetectorOptionsCli.ResumeAndMergeRefuseResultsOfAnotherConfiguration
    DetectorOptionsCli.EvalAndDetectGiveTheSameOutcomesForTheSameOptions
    InputFrameCli.ATiltedLoweredScanIsLevelledAndItsChairPosedInTheInputFrame
    InputFrameCli.AYUpScanIsTurnedByUpAndAKnownFloorShiftedByFloorZ
    InputFrameCli.EvalTakesTheInputOptionsAndRefusesBadOnesBeforeAnyScan
    EvalCli.AnUnreadableSceneIsReportedAndTheRunGoesOn
    EvalCli.MergedShardsGiveTheUnshardedReport
    EvalCli.ARerunNeedsResumeOrOverwriteAndOverwriteReplacesTheOutputs
    DetectorOptionsCli.FarPointsAreCountedAndFarCoordinatesRecentredNotRounded
    DetectorOptionsCli.EveryComputingCommandTakesThreadsAndAnswersTheSameOnAny
    DetectorOptionsCli.DetectWarnsOfAFloorNotAtZeroASensorInAClusterAndAnotherScansTruth
    VpodCli.DbBuildDefaultTakesTheObjectsOfEveryObjectsFolder
    SensorOptions.DbBuildFromModelsTakesTheNormalRadiusFromTheManifestsSensor
  )
  exclude=("-E" "^($(IFS='|'; echo "${heavy_tests[*]}"))\$")
else
  build_dir="$root/build"
  # The benchmarks too: .ci/run's smoke run uses this build's vpod_bench.
  bash "$root/tools/build.sh" "$build_dir" -DVPOD_SANITIZE=OFF -DVPOD_BUILD_TESTS=ON \
    -DVPOD_BUILD_BENCH=ON -DVPOD_WITH_PCL=ON -DVPOD_BUILD_FUZZERS=OFF
  exclude=()
fi
ctest --test-dir "$build_dir" --output-on-failure --no-tests=error -j "$(nproc)" "${exclude[@]}"
