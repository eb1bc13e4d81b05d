#!/usr/bin/env bash
# Builds everything with AddressSanitizer + UndefinedBehaviorSanitizer
# (cmake --preset asan, build-asan/) and runs the test suite under it.
#
#   scripts/sanitize.sh               the whole suite
#   scripts/sanitize.sh --quick       without the tests labelled slow (for CI
#                                     time budgets); they run in the Release suite
#   scripts/sanitize.sh --build-only  configure and build, run nothing
#   scripts/sanitize.sh --no-build    run the suite as built (scripts/test.sh
#                                     builds first, to time the two apart)
#   extra arguments go to ctest       e.g. scripts/sanitize.sh -R CloudIo,
#                                     or -L unit for the unit tests alone
#
# --quick leaves out the tests labelled slow (regcal_test_labels in the
# modules' CMakeLists.txt): the sweeps over many random scenes, each a full
# calibration (or fusion) per seed and 10-30x slower under ASan: the 50-seed
# accuracy tests, the 20-seed 64-ring-lidar accuracy tests, the 24-scene
# outline-correction and uncertainty statistics of the perspective solve, the
# 30-80-scene fusion scores and the brute-force mesh-locator comparison. Each
# code path they run is run by a test that stays (one calibration per
# formulation and camera model, the covariance, the joint multi-frame solve,
# the solve without a guess, the CLI tests with the real binary, the
# single-scene fusion tests); they only add more random scenes. Measured on 2
# shared cores (docs/robustness.md): the build 30 min, the whole suite 1018 s
# of ctest, --quick 650 s of it.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=build-asan
JOBS="${REGCAL_JOBS:-$(nproc)}"
ctest_args=()
build=1
run=1
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) ctest_args=(-LE slow) ;;
    --build-only) run=0 ;;
    --no-build) build=0 ;;
    *) break ;;
  esac
  shift
done
if [ "$build" -eq 1 ]; then
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    cmake --preset asan > /dev/null
  fi
  cmake --build "$BUILD_DIR" -j "$JOBS"
fi
[ "$run" -eq 1 ] || exit 0
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" "${ctest_args[@]}" "$@"
