#!/usr/bin/env bash
# README command 2: set up, build, and run the whole test suite (ctest).
# Exits non-zero on any failure. Extra arguments go to ctest (e.g. -L unit).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${APV_BUILD_DIR:-$root/build}
bash "$root/scripts/build.sh"
run=()
# One X server for the whole run: the render tests draw into real windows.
[ -n "${DISPLAY:-}" ] || run=(xvfb-run -a -s "-screen 0 1280x1024x24 -noreset")
cd "$build"
"${run[@]}" ctest --output-on-failure --timeout 900 "$@"
