#!/usr/bin/env bash
# GLAMR-Bench set-up: installs the Debian packages, configures and builds in Release, then
#   bash scripts/setup.sh          set up only
#   bash scripts/setup.sh demo     set up, then run the main job on the embedded default
#   bash scripts/setup.sh test     set up, then run every test (what CI runs)
# Running it again only rebuilds what changed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${GLAMR_BUILD_DIR:-$root/build}"
jobs="${GLAMR_JOBS:-$(nproc)}"
what="${1:-setup}"

bash "$root/scripts/install-deps.sh"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" -j "$jobs"

case "$what" in
  setup) ;;
  demo) bash "$root/scripts/demo.sh" "$build" ;;
  test)
    if [ ! -d "$root/../shared" ]; then
      echo "note: ../shared is absent: tests that need the shared mocap/body material are skipped (each says why)"
    fi
    ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 1200
    ;;
  *) echo "usage: scripts/setup.sh [setup|demo|test]" >&2; exit 2 ;;
esac
