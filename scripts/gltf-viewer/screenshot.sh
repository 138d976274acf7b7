#!/bin/bash
# Screenshot of a `glamr export gltf` file in headless Chromium with three.js (from npm):
#   scripts/gltf-viewer/screenshot.sh FILE.glb OUT.png [FRAME] [WIDTHxHEIGHT]
# Needs chromium and npm (three is installed into a cache folder, $GLAMR_THREE_DIR or
# ~/.cache/glamr-three, once).
set -euo pipefail
glb=$1; out=$2; frame=${3:-0}; size=${4:-960x540}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
three=${GLAMR_THREE_DIR:-$HOME/.cache/glamr-three}
if [[ ! -f "$three/node_modules/three/build/three.module.js" ]]; then
  mkdir -p "$three"
  (cd "$three" && npm install --no-audit --no-fund --silent three@0.160.0)
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here/index.html" "$work/index.html"
ln -s "$three/node_modules" "$work/node_modules"
cp "$glb" "$work/anim.glb"
chromium=$(command -v chromium || command -v chromium-browser)
# Rendering happens on the first frames after loading; virtual time gives it a fixed budget.
timeout 120 "$chromium" --headless=new --no-sandbox --disable-gpu --use-gl=swiftshader --enable-unsafe-swiftshader \
  --allow-file-access-from-files --hide-scrollbars --window-size="${size/x/,}" --virtual-time-budget=15000 \
  --user-data-dir="$work/profile" --screenshot="$(realpath -m "$out")" "file://$work/index.html?frame=$frame" 2>"$work/log" ||
  { cat "$work/log" >&2; exit 1; }
echo "wrote $out"
