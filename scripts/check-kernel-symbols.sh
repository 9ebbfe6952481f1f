#!/usr/bin/env bash
# Fails when an object compiled for a wider instruction set (the x86-64-v3
# preintegration kernel) defines anything but its own entry points: a weak
# symbol there is an inline function emitted out of line with AVX2 code, and
# the linker may use that copy for the whole library, so that a CPU without
# AVX2 would crash in code that is meant to be portable.
# Usage: check-kernel-symbols.sh OBJECT...
set -euo pipefail
command -v nm >/dev/null || { echo "nm is not installed (binutils)"; exit 1; }
status=0
for object in "$@"; do
  # Global (T, D, B) and weak (W, V) definitions; DW.ref.__gxx_personality_v0
  # is data the unwinder needs, the same in every object.
  symbols=$(nm -C --defined-only "$object") || { echo "cannot read $object"; exit 1; }
  bad=$(echo "$symbols" | awk '$2 ~ /^[TDBWVu]$/' |
    grep -v -E ' apv::preintegration_x86_64_v3::(BuildItems|ScratchBytes)\(' |
    grep -v 'DW.ref.__gxx_personality_v0' || true)
  if [ -n "$bad" ]; then
    echo "$object defines symbols other than its entry points:"
    echo "$bad"
    status=1
  else
    echo "$object: only its entry points"
  fi
done
exit $status
