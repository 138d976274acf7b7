#!/usr/bin/env bash
# Builds the project with AddressSanitizer and UndefinedBehaviorSanitizer (-DGLAMR_SANITIZE=ON)
# in build-asan/ and runs every unit test there (what CI runs after the plain tests):
#   bash scripts/sanitize.sh [CTEST_ARGS...]      e.g. -R core_test, -L motion
# Environment: GLAMR_ASAN_BUILD (folder, default build-asan), GLAMR_JOBS (build and test jobs).
# The build is -O1 (CMakeLists.txt) and leaves out the benchmark programs (GLAMR_BUILD_BENCH=OFF).
# Measured build and test times: docs/sanitizers.md.
#
# Leak detection is off: LibTorch, OSMesa and OpenCV keep allocations alive at exit (thread
# pools, driver state) that LeakSanitizer reports as leaks of the test binaries; our own code's
# leaks are caught by the fuzz targets (scripts/fuzz.sh), which run with detect_leaks=1.
# scripts/asan.supp holds the few reports of third-party code that are not ours to fix.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${GLAMR_ASAN_BUILD:-$root/build-asan}"
jobs="${GLAMR_JOBS:-$(nproc)}"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DGLAMR_SANITIZE=ON -DGLAMR_BUILD_BENCH=OFF
fi
cmake --build "$build" -j "$jobs"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1:detect_odr_violation=0:suppressions=$root/scripts/asan.supp}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$root/scripts/ubsan.supp}"
# The timeout is generous: sanitized code runs 2-3x slower.
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 2400 "$@"
