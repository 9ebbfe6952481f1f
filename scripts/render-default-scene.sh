#!/usr/bin/env bash
# README command 1: set up, build, and render the bundled default scene (the
# InVesalius skull CT) with the adaptive preintegrated mapper. Writes an
# OpenEXR image (R, G, B, A, Z, SampleCount) and a PNG, and prints their
# paths and the render time.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${APV_BUILD_DIR:-$root/build}
bash "$root/scripts/build.sh"
out=${APV_OUTPUT_DIR:-$root/out}
mkdir -p "$out"
run=()
[ -n "${DISPLAY:-}" ] || run=(xvfb-run -a -s "-screen 0 1280x1024x24 -noreset")
"${run[@]}" "$build/bin/apvRenderVolume" --scene cranium \
  --file "$build/Data/cranium-int16-256x256x108.raw" --size 800x800 --repeat 3 \
  --output "$out/default-scene"
