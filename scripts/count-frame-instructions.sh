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
# With APV_SIMULATE=1, callgrind also simulates the branch predictor and the
# caches (about 4 times slower) and the rows add mispredicted conditional
# branches (Bcm), first-level data misses (D1mr) and last-level ones (DLmr,
# the simulated last level is this CPU's L3).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${APV_BUILD_DIR:-$root/build}
command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install valgrind)"; exit 1; }
[ -x "$build/bin/apvRenderVolume" ] || { echo "no $build/bin/apvRenderVolume: run scripts/build.sh first"; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
run=()
[ -n "${DISPLAY:-}" ] || run=(xvfb-run -a -s "-screen 0 1280x1024x24 -noreset")
simulate=()
show=Ir
if [ "${APV_SIMULATE:-0}" = 1 ]; then
  simulate=(--branch-sim=yes --cache-sim=yes)
  show=Ir,Bcm,D1mr,DLmr
fi
"${run[@]}" valgrind --tool=callgrind "${simulate[@]}" --callgrind-out-file="$out/callgrind.out" \
  "$build/bin/apvRenderVolume" --scene cranium --file "$build/Data/cranium-int16-256x256x108.raw" \
  --size 256x256 --threads 1 --repeat 1 --output "$out/frame" "$@" > "$out/log" 2>&1 ||
  { cat "$out/log"; exit 1; }
grep -E "^samples:" "$out/log" || true
# sed, not head: head would close the pipe early, and pipefail would then
# fail the script with grep's SIGPIPE.
callgrind_annotate --show="$show" "$out/callgrind.out" 2>/dev/null | grep -E "PROGRAM TOTALS|^ *[0-9,]+ \(" |
  sed -n "1,${APV_TOP:-16}p" | cut -c1-200
