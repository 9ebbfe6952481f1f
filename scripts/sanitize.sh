#!/usr/bin/env bash
# The sanitizer runs (issue 12), in build folders of their own next to the
# main one, so that neither build disturbs the other:
#
#   bash scripts/sanitize.sh [address|thread] [core|render] [ctest arguments...]
#
# address (default): AddressSanitizer + UndefinedBehaviorSanitizer; any
#   report fails the run (UBSan does not recover, ASan aborts on its first
#   error, leaks included).
# thread: ThreadSanitizer, for the threaded paths (the table build's
#   workers, the ray caster's threads).
# core (default): the VTK-free core and its GoogleTest suite (label unit),
#   about 5 minutes on 2 cores. render: the whole project, then the unit,
#   render and fuzz-corpus tests (the mapper through VTK); VTK, Mesa and MPI are not
#   instrumented, so leak checking is off there (their own allocations at
#   exit are not ours to fix).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
kind=${1:-address}
scope=${2:-core}
shift $(($# > 2 ? 2 : $#))
case "$kind" in
  address) flavour=ASAN ;;
  thread) flavour=TSAN ;;
  *) echo "sanitize.sh: unknown sanitizer '$kind' (address or thread)" >&2; exit 2 ;;
esac
case "$scope" in
  core) core_only=ON; labels=unit ;;
  render) core_only=OFF; labels='unit|render|fuzz' ;;
  *) echo "sanitize.sh: unknown scope '$scope' (core or render)" >&2; exit 2 ;;
esac
build=${APV_SANITIZE_BUILD_DIR:-$root/build-$kind-$scope}
bash "$root/scripts/setup.sh"
mkdir -p "$build"
echo "sanitize: configuring $build"
# Warnings stay errors in the main build; GCC's sanitizer instrumentation
# adds false positives of its own (-Wmaybe-uninitialized and the like).
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DAPV_CORE_ONLY="$core_only" -DAPV_SANITIZE="$flavour" -DAPV_WARNINGS_AS_ERRORS=OFF \
  >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; echo "sanitize: configure failed"; exit 1; }
echo "sanitize: compiling (log: $build/build.log)"
cmake --build "$build" --parallel "$(nproc)" >"$build/build.log" 2>&1 ||
  { tail -50 "$build/build.log"; echo "sanitize: compile failed"; exit 1; }

# Reports go to stderr, which ctest keeps for failed tests.
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
if [ "$scope" = core ]; then
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
else
  export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
fi
export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=$root/scripts/tsan-suppressions.txt
run=()
[ "$scope" = core ] || [ -n "${DISPLAY:-}" ] || run=(xvfb-run -a -s "-screen 0 1280x1024x24 -noreset")
cd "$build"
# Style checks are the main suite's business; sanitized code runs several
# times slower, hence the longer timeout.
# The fuzzers' corpus replays run here too (label fuzz), under these
# sanitizers; the bounded fuzzing run has a clang build of its own.
"${run[@]}" ctest --output-on-failure --timeout 1800 -L "$labels" -E '^Style\.|^Fuzz\.Bounded$' "$@"
