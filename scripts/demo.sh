#!/usr/bin/env bash
# The main job on the embedded default: everything here runs without ../shared.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${1:-$root/build}"
out="$root/out/demo"
mkdir -p "$out"
glamr="$build/glamr"
"$glamr" body export --out "$out/default_body.npz" --obj "$out/default_body_rest.obj"
"$glamr" body export --obj "$out/default_body_posed.obj" --pose L_shoulder:0,0,-1.1 --pose R_shoulder:0,0,1.1 \
  --pose L_hip:-0.5,0,0 --pose R_knee:0.9,0,0
"$glamr" body info "$out/default_body.npz"
echo "demo outputs in $out"
