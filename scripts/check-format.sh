#!/usr/bin/env bash
# Fails (and names the files) when a C++ file of the project is not formatted
# as .clang-format says. Usage: check-format.sh [SOURCE_DIR]
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
command -v clang-format >/dev/null || { echo "clang-format is not installed (scripts/setup.sh)"; exit 1; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  files=$(git ls-files --cached --others --exclude-standard -- '*.h' '*.cxx' '*.cpp' '*.txx')
else
  files=$(find . -path ./build -prune -o \( -name '*.h' -o -name '*.cxx' -o -name '*.cpp' -o -name '*.txx' \) -print)
fi
bad=()
for f in $files; do
  [ -f "$f" ] || continue
  clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -ne 0 ]; then
  echo "not formatted (run clang-format -i on them):"
  printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "all $(echo "$files" | wc -w) C++ files are formatted"
