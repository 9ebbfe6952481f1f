#!/usr/bin/env bash
# Deterministic cost of one CT frame, for A/B comparisons of code changes on
# a noisy machine (wall-clock medians here vary by up to 1.5x between runs,
# and this VM has no hardware counters for perf stat). Runs apvRenderVolume
# under callgrind at 256x256 on one thread (about a minute) and prints the
# total instruction count and the functions that cost most. The total also
# counts start-up and reading the data (about 4.4 G); compare totals of two
# builds, or the per-function rows.
# Usage: count-frame-instructions.sh [apvRenderVolume options...]
#   e.g. count-frame-instructions.sh --sampling uniform
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${APV_BUILD_DIR:-$root/build}
command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install valgrind)"; exit 1; }
[ -x "$build/bin/apvRenderVolume" ] || { echo "no $build/bin/apvRenderVolume: run scripts/build.sh first"; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
run=()
[ -n "${DISPLAY:-}" ] || run=(xvfb-run -a -s "-screen 0 1280x1024x24 -noreset")
"${run[@]}" valgrind --tool=callgrind --callgrind-out-file="$out/callgrind.out" \
  "$build/bin/apvRenderVolume" --scene cranium --file "$build/Data/cranium-int16-256x256x108.raw" \
  --size 256x256 --threads 1 --repeat 1 --output "$out/frame" "$@" > "$out/log" 2>&1 ||
  { cat "$out/log"; exit 1; }
grep -E "^samples:" "$out/log" || true
callgrind_annotate "$out/callgrind.out" 2>/dev/null | grep -E "PROGRAM TOTALS|^ *[0-9,]+ \(" |
  head -${APV_TOP:-16} | cut -c1-160
