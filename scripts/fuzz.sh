#!/usr/bin/env bash
# The fuzzers (issue 12, section 5): libFuzzer, with AddressSanitizer and
# UndefinedBehaviorSanitizer over the project's code, in a clang build
# folder of its own next to the main one (build-fuzz):
#
#   bash scripts/fuzz.sh [seconds per target] [target...]
#
# Targets (Testing/Fuzz): RaySampler, SceneFile, VolumeFile, PatchIndex;
# all of them by default, 60 seconds each, one after the other. Each
# starts from its committed corpus (Testing/Fuzz/corpus/NAME, only read)
# and from a working corpus (build-fuzz/corpus/NAME) that grows from run to
# run. A crash, a failed check, a leak (RaySampler), an input slower than
# 10 s or one that needs more than 4 GiB fails the run and leaves the input
# in build-fuzz/crashes/NAME/. Once the bug is fixed, copy that input into
# Testing/Fuzz/corpus/NAME/: the regular build replays the committed
# corpus as the test Fuzz.NAME.Corpus.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
shift $(($# > 0 ? 1 : 0))
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(RaySampler SceneFile VolumeFile PatchIndex)
case "$seconds" in
  '' | *[!0-9]*) echo "fuzz.sh: the seconds per target must be a whole number, not '$seconds'" >&2; exit 2 ;;
esac
build=${APV_FUZZ_BUILD_DIR:-$root/build-fuzz}
bash "$root/scripts/setup.sh"
mkdir -p "$build"
echo "fuzz: configuring $build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DAPV_FUZZ=ON -DAPV_WARNINGS_AS_ERRORS=OFF >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; echo "fuzz: configure failed"; exit 1; }
echo "fuzz: compiling (log: $build/build.log)"
cmake --build "$build" --parallel "$(nproc)" \
  --target "${targets[@]/#/apvFuzz}" >"$build/build.log" 2>&1 ||
  { tail -50 "$build/build.log"; echo "fuzz: compile failed"; exit 1; }

export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=()
for target in "${targets[@]}"; do
  corpus="$build/corpus/$target"
  crashes="$build/crashes/$target"
  mkdir -p "$corpus" "$crashes"
  # VTK's own singletons (not instrumented) outlive an input: leak checks
  # only where no VTK object is made.
  leaks=0
  [ "$target" = RaySampler ] && leaks=1
  dict=()
  seeds=("$root/Testing/Fuzz/corpus/$target")
  case "$target" in
    SceneFile) dict=(-dict="$root/Testing/Fuzz/json.dict"); seeds+=("$root/Testing/Scenes") ;;
    PatchIndex) dict=(-dict="$root/Testing/Fuzz/json.dict") ;;
  esac
  echo "fuzz: $target for ${seconds} s (log: $build/$target.log)"
  status=0
  (cd "$build" && ASAN_OPTIONS=detect_leaks=$leaks "$build/bin/apvFuzz$target" \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len=4096 \
    -detect_leaks=$leaks -print_final_stats=1 -artifact_prefix="$crashes/" "${dict[@]}" \
    "$corpus" "${seeds[@]}") >"$build/$target.log" 2>&1 || status=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/$target.log" | grep -o '[0-9]*$' || true)
  coverage=$(grep -o 'cov: [0-9]*' "$build/$target.log" | tail -1 || true)
  if [ "$status" -ne 0 ]; then
    failed+=("$target")
    grep -E 'ERROR|fuzz check failed|SUMMARY|Test unit written|deadly signal|timeout' \
      "$build/$target.log" | head -20 || true
    echo "fuzz: $target FAILED after ${runs:-?} inputs; its input is in $crashes"
  else
    echo "fuzz: $target passed ${runs:-?} inputs ($coverage edges, corpus $(ls "$corpus" | wc -l) files)"
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: failed: ${failed[*]}"
  exit 1
fi
echo "fuzz: all ${#targets[@]} targets passed"
