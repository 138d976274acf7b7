#!/usr/bin/env bash
# Builds the fuzz targets of fuzz/ (clang's libFuzzer with ASan and UBSan) in build-fuzz/ and
# runs them, each from its committed seed corpus (fuzz/corpus/<target>/):
#   bash scripts/fuzz.sh TARGET SECONDS     one target (bvh, asf_amc, npy, amass, spec, obs, gltf, weights)
#   bash scripts/fuzz.sh all SECONDS        every target, one after the other
# New inputs go to build-fuzz/corpus/<target>/ (the committed corpus is only read); a crash,
# leak or sanitizer report stops the run with its input saved as build-fuzz/crash-<target>-*.
# Environment: GLAMR_FUZZ_BUILD (folder, default build-fuzz), GLAMR_JOBS (build jobs),
# CXX (default clang++-14), GLAMR_FUZZ_ARGS (more libFuzzer flags).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${GLAMR_FUZZ_BUILD:-$root/build-fuzz}"
jobs="${GLAMR_JOBS:-$(nproc)}"
targets=(bvh asf_amc npy amass spec obs gltf weights)
what="${1:-}"
seconds="${2:-60}"
if [ -z "$what" ]; then
  echo "usage: scripts/fuzz.sh TARGET|all [SECONDS]   (targets: ${targets[*]})" >&2
  exit 2
fi
if [ "$what" = all ]; then
  run=("${targets[@]}")
else
  run=("$what")
  found=0
  for t in "${targets[@]}"; do [ "$t" = "$what" ] && found=1; done
  if [ $found = 0 ]; then echo "scripts/fuzz.sh: unknown target '$what' (${targets[*]})" >&2; exit 2; fi
fi
cxx="${CXX:-clang++-14}"
cc="${CC:-clang-14}"
if ! command -v "$cxx" > /dev/null; then
  echo "scripts/fuzz.sh: $cxx not found: install the Debian packages clang-14 and libfuzzer-14-dev" >&2
  exit 1
fi
if [ ! -f "$build/CMakeCache.txt" ]; then
  CXX="$cxx" CC="$cc" cmake -S "$root/fuzz" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$build.configure.log" 2>&1 ||
    { cat "$build.configure.log" >&2; exit 1; }
fi
names=()
for t in "${run[@]}"; do names+=("fuzz_$t"); done
cmake --build "$build" -j "$jobs" --target "${names[@]}"

# Third-party code (yaml-cpp, libzip, OpenCV) is not instrumented; its leaks would be ours to
# report too, so leak detection stays on. UBSan aborts on the first report.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:allocator_may_return_null=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
for t in "${run[@]}"; do
  mkdir -p "$build/corpus/$t"
  seeds="$root/fuzz/corpus/$t"
  echo "== fuzz_$t for ${seconds} s (seeds: fuzz/corpus/$t, $(ls "$seeds" 2>/dev/null | wc -l) files)"
  # -max_len 65536: room for real files; -rss_limit_mb 2048: a run that needs more is a finding.
  # shellcheck disable=SC2086
  if ! "$build/fuzz_$t" "$build/corpus/$t" "$seeds" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
      -timeout=10 -print_final_stats=1 -artifact_prefix="$build/crash-$t-" ${GLAMR_FUZZ_ARGS:-} 2>&1 |
      tee "$build/fuzz_$t.log" | grep -E "^#[0-9]+[[:space:]]+(INITED|DONE)|ERROR|SUMMARY|stat::|^fuzz:" ; then
    :
  fi
  echo "fuzz_$t: corpus $build/corpus/$t: $(find "$build/corpus/$t" -type f | wc -l) files, $(du -sk --apparent-size "$build/corpus/$t" | cut -f1) KiB"
  if grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|^fuzz: |SUMMARY: " "$build/fuzz_$t.log"; then
    echo "fuzz_$t: FOUND A PROBLEM (see $build/fuzz_$t.log and $build/crash-$t-*)" >&2
    status=1
  fi
done
exit $status
