#!/usr/bin/env bash
# Installs what is missing (setup.sh), configures and builds the project into
# build/ (or $APV_BUILD_DIR). Usage: build.sh [extra cmake arguments]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${APV_BUILD_DIR:-$root/build}
bash "$root/scripts/setup.sh"
mkdir -p "$build"
echo "build: configuring $build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; echo "build: configure failed"; exit 1; }
echo "build: compiling (log: $build/build.log)"
cmake --build "$build" --parallel "$(nproc)" >"$build/build.log" 2>&1 ||
  { tail -50 "$build/build.log"; echo "build: compile failed"; exit 1; }
echo "build: done"
