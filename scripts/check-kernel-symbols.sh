#!/usr/bin/env bash
# Fails when an object compiled for a wider instruction set (the x86-64-v3
# preintegration kernel) has AVX code (VEX/EVEX-encoded instructions, whose
# mnemonics start with "v") in any function other than its own entry points
# and their file-local helpers. Such a function is an inline one emitted out
# of line (a weak symbol): the linker may use that copy for the whole
# library, so that a CPU without AVX2 would crash in code meant to be
# portable. Weak copies compiled for the baseline (as at -O0) are fine.
# Usage: check-kernel-symbols.sh OBJECT...
set -euo pipefail
command -v objdump >/dev/null || { echo "objdump is not installed (binutils)"; exit 1; }
status=0
for object in "$@"; do
  [ -f "$object" ] || { echo "cannot read $object"; exit 1; }
  # Functions with external linkage (global or weak), with their code.
  shared=$(nm --defined-only "$object" | awk '$2 ~ /^[TWu]$/ {print $3}' |
    grep -v -E 'preintegration_x86_64_v3[0-9]*(BuildItems|ScratchBytes)' || true)
  bad=()
  for symbol in $shared; do
    if objdump -d --no-show-raw-insn --disassemble="$symbol" "$object" |
      grep -qE '^\s+[0-9a-f]+:\s+v[a-z0-9]+\s'; then
      bad+=("$(echo "$symbol" | c++filt)")
    fi
  done
  if [ ${#bad[@]} -ne 0 ]; then
    echo "$object: AVX code in functions the linker may share with the rest of the library:"
    printf '  %s\n' "${bad[@]}"
    status=1
  else
    echo "$object: $(echo "$shared" | grep -c . || true) shared functions besides the entry points, none with AVX code"
  fi
done
exit $status
