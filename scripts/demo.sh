#!/usr/bin/env bash
# The main job on the embedded default (procedural body and motion; no data needed): build a
# Dynamic-Human3.6M-style benchmark sequence, render a motion check video, and run the GLAMR
# pipeline on the sequence when the trained weights are in models/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${1:-$root/build}"
out="$root/out/demo"
mkdir -p "$out"
glamr="$build/glamr"
"$glamr" body export --out "$out/default_body.npz" --obj "$out/default_body_rest.obj"
"$glamr" body info "$out/default_body.npz" | head -9
"$glamr" synth "$root/scenes/dynamic-h36m.yaml" --out "$out/dynamic-h36m" --sequences 1
"$glamr" render motion --procedural 7 --duration 6 --out "$out/procedural_walk.mp4"
if [ -f "$root/models/infiller.pt" ] && [ -f "$root/models/trajpred.pt" ]; then
  "$glamr" run "$out/dynamic-h36m/seq_0000" --out "$out/run/seq_0000"
else
  echo "models/infiller.pt or models/trajpred.pt missing: skipping glamr run (train them with glamr train)"
fi
echo "demo outputs in $out: benchmark sequence (frames, video.mp4, gt.npz, obs.npz), procedural_walk.mp4, default body"
