#!/usr/bin/env bash
# The main job on the embedded default (procedural body, the real clips of scenes/motion, the committed weights; no
# data needed): `glamr bench` builds a Dynamic-Human3.6M-style benchmark, runs GLAMR on it,
# scores it against the baselines and renders the overlays, writing out/demo/report.html.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${1:-$root/build}"
out="$root/out/demo"
"$build/glamr" bench "$root/scenes/dynamic-h36m.yaml" --out "$out"
echo "open $out/report.html in a browser (tables, per-frame plots, overlay videos)"
