#!/usr/bin/env bash
# The numerical core (Rendering/Core, Filters/Core) is plain C++: fails when a
# core file includes a VTK header. Usage: check-core-includes.sh [SOURCE_DIR]
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
dirs=()
for d in Rendering/Core Filters/Core; do [ -d "$d" ] && dirs+=("$d"); done
hits=$(grep -rnE '^\s*#\s*include\s*[<"](vtk|VTK)' "${dirs[@]}" || true)
if [ -n "$hits" ]; then
  echo "core files include VTK headers:"
  echo "$hits"
  exit 1
fi
echo "no VTK include in ${dirs[*]} ($(find "${dirs[@]}" -name '*.h' -o -name '*.cxx' | wc -l) files)"
