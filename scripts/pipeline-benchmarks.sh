#!/bin/bash
# Runs `glamr run` with one config on the project's pipeline benchmarks and prints each one's
# overall G-MPJPE (and, with --baselines, the linear baseline's and the ratio), so that a
# change to the pipeline or a network is compared on the same benchmarks in minutes.
#
#   scripts/pipeline-benchmarks.sh [--config CFG] [--name NAME] [--work DIR] [--baselines]
#                                  [BENCHMARK...]
#
# BENCHMARK (default: v5 v13, the tuning benchmarks):
#   v5     dynamic-h36m, val split, seed 5, 20 sequences (the tuning benchmark of docs/pipeline.md)
#   v13    the same with seed 13 (not used to select any checkpoint)
#   tr5    dynamic-h36m, train split, seed 5, 20 sequences (motion the networks were trained on)
#   s11    dynamic-h36m, test split, seed 11, 20 sequences (report once, never tune on it)
#   s2022  dynamic-h36m, test split, the spec's default seed and 4 sequences
#   s7     dynamic-h36m, test split, seed 7, 8 sequences
#   ow     scenes/occluded-walk.yaml      crowd  scenes/crowd.yaml
# Missing inputs are built under DIR (default /tmp/glamr-benchmarks): the motion library from
# ../shared/mocap and each benchmark by `glamr synth`; they are reused by later calls. Results go
# to DIR/runs/NAME/BENCHMARK (NAME defaults to the config's file name). A config that matches
# against a motion library (`motions:`) gets DIR's library instead (--match-motions); the
# ablations of --baselines run with the same config. Run from the repository root after the
# build (build/glamr).
set -euo pipefail

cfg=scenes/glamr-run.yaml
name=""
work=/tmp/glamr-benchmarks
baselines=0
benches=()
while [ $# -gt 0 ]; do
  case "$1" in
    --config) cfg="$2"; shift 2 ;;
    --name) name="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --baselines) baselines=1; shift ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    -*) echo "pipeline-benchmarks.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) benches+=("$1"); shift ;;
  esac
done
[ ${#benches[@]} -gt 0 ] || benches=(v5 v13)
[ -n "$name" ] || name=$(basename "$cfg" .yaml)
glamr=build/glamr
[ -x "$glamr" ] || { echo "pipeline-benchmarks.sh: $glamr not found; build first (README)" >&2; exit 1; }
[ -f "$cfg" ] || { echo "pipeline-benchmarks.sh: config '$cfg' not found" >&2; exit 1; }

lib="$work/motionlib"
need_lib() {
  [ -f "$lib/index.json" ] && return
  [ -d ../shared/mocap ] || { echo "pipeline-benchmarks.sh: ../shared/mocap is missing: the motion library cannot be built" >&2; exit 1; }
  echo "importing ../shared/mocap -> $lib"
  mkdir -p "$work"
  "$glamr" motion import ../shared/mocap --out "$lib" > "$work/import.log" 2>&1
}

split_spec() {  # split_spec SPLIT: a copy of the dynamic-h36m spec with that split
  local out="$work/dynamic-h36m-$1.yaml"
  sed "s/split: test/split: $1/" scenes/dynamic-h36m.yaml > "$out"
  echo "$out"
}
build_bench() {
  local b="$1" dir="$work/bench/$1"
  [ -f "$dir/.complete" ] && return
  need_lib
  local spec args
  case "$b" in
    v5) spec=$(split_spec val); args="--sequences 20 --seed 5" ;;
    v13) spec=$(split_spec val); args="--sequences 20 --seed 13" ;;
    tr5) spec=$(split_spec train); args="--sequences 20 --seed 5" ;;
    s11) spec=scenes/dynamic-h36m.yaml; args="--sequences 20 --seed 11" ;;
    s2022) spec=scenes/dynamic-h36m.yaml; args="" ;;
    s7) spec=scenes/dynamic-h36m.yaml; args="--sequences 8 --seed 7" ;;
    ow) spec=scenes/occluded-walk.yaml; args="" ;;
    crowd) spec=scenes/crowd.yaml; args="" ;;
    *) echo "pipeline-benchmarks.sh: unknown benchmark '$b' (see --help)" >&2; exit 2 ;;
  esac
  echo "synth $b"
  rm -rf "$dir"
  mkdir -p "$work/bench"
  # shellcheck disable=SC2086
  "$glamr" synth "$spec" --out "$dir" --mocap "$lib" $args > "$work/bench/$b.log" 2>&1
  touch "$dir/.complete"
}

# A config that matches against a motion library (infill_match, trajectory_match) gets this
# script's own library in their place (--match-motions), the one the benchmarks were built
# from, so that its train split never holds a benchmark's clips (glamr run refuses a split that
# does).
match=()
if grep -Eq '^[[:space:]]+motions:' "$cfg"; then
  need_lib
  match=(--match-motions "$lib")
  echo "config $cfg with --match-motions $lib"
fi

rows=()
for b in "${benches[@]}"; do
  build_bench "$b"
  gt="$work/bench/$b"
  out="$work/runs/$name/$b"
  rm -rf "$out"
  mkdir -p "$out"
  for s in "$gt"/seq_*; do
    [ -d "$s" ] || continue
    "$glamr" run "$s" --out "$out/$(basename "$s")" --threads 1 --config "$cfg" "${match[@]}" > "$out/$(basename "$s").log" 2>&1 ||
      { echo "pipeline-benchmarks.sh: glamr run failed on $s (log: $out/$(basename "$s").log)" >&2; exit 1; }
  done
  bl=(--baselines none)
  [ $baselines = 1 ] && bl=()
  # The ablations that run the pipeline (w/o trajectory predictor, w/o opt. ego) take the config too.
  "$glamr" eval "$out" --gt "$gt" "${bl[@]}" --config "$cfg" "${match[@]}" --out "$out.eval" > "$out.eval.log" 2>&1 ||
    { echo "pipeline-benchmarks.sh: glamr eval failed on $b (log: $out.eval.log)" >&2; exit 1; }
  # glamr eval names the result's method after its folder ($b).
  rows+=("$(python3 - "$out.eval/table1.json" "$b" <<'EOF'
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
overall = {r["method"]: r["values"]["g_mpjpe"] for r in rows if r["sequence"] == "overall"}
glamr = overall[sys.argv[2]]
lin = overall.get("estimates + linear interp. + static camera")
cells = [sys.argv[2], "%.1f" % glamr]
if lin is not None:
    cells += ["%.1f" % lin, "%.2f" % (glamr / lin)]
print("| " + " | ".join(cells) + " |")
EOF
)")
done

echo
echo "config $cfg ($name), G-MPJPE mm, results under $work/runs/$name"
if [ $baselines = 1 ]; then
  echo "| benchmark | GLAMR | linear baseline | ratio |"
  echo "|---|---:|---:|---:|"
else
  echo "| benchmark | GLAMR |"
  echo "|---|---:|"
fi
printf '%s\n' "${rows[@]}"
