#!/usr/bin/env bash
# mpiexec -n K apvRenderVolume --scene-file F: rank 0 writes the PNG and the
# EXR, which match the single-process render (the processes' pieces are
# sampled at their faces: PSNR well above what any configuration of the
# study reaches, not bit-equal), and prints the distributed split.
# Usage: test-command-line.sh MPIEXEC RENDERER COMPARE SCENES_DIR TEMP_DIR
set -u
mpiexec=$1 renderer=$2 compare=$3 scenes=$4 temp=$5/command-line
rm -rf "$temp" && mkdir -p "$temp"
fail=0
# Each step's seconds, so that a slow run under load is told from a hang
# (each mpiexec has its own timeout, which names the step that hung).
last=$SECONDS
took() { echo "$1 took $((SECONDS - last)) s"; last=$SECONDS; }
common=(--scene-file "$scenes/engine.json" --size 96x80)
if ! "$renderer" "${common[@]}" --output "$temp/one" > "$temp/one.log" 2>&1; then
  echo "FAILED: the single-process render"; cat "$temp/one.log"; exit 1
fi
for run in "2 packages samples" "3 packages fragments" "3 images samples"; do
  read -r np path package <<< "$run"
  name="np$np-$path-$package"
  if ! timeout --kill-after=10 120 "$mpiexec" --allow-run-as-root --oversubscribe -np "$np" \
    "$renderer" "${common[@]}" --compositing-path "$path" --package "$package" \
    --output "$temp/$name" > "$temp/$name.log" 2>&1; then
    echo "FAILED: $name did not render"; tail -20 "$temp/$name.log"; fail=1; continue
  fi
  for key in processes sampling-seconds-min sampling-seconds-max exchange-seconds-max \
    compositing-seconds-max gather-seconds-max bytes-exchanged compositing-path \
    peak-resident-mb-per-process-max cpu-seconds-all-processes; do
    grep -q "^$key: " "$temp/$name.log" || { echo "FAILED: $name printed no '$key'"; fail=1; }
  done
  grep -q "^compositing-path: $path" "$temp/$name.log" || { echo "FAILED: $name took another path"; fail=1; }
  [ "$(grep -c '^png: ' "$temp/$name.log")" = 1 ] || { echo "FAILED: $name: not one writer"; fail=1; }
  psnr=$("$compare" --reference "$temp/one.exr" --image "$temp/$name.exr" | sed -n 's/^psnr-db: //p')
  if ! awk -v p="$psnr" 'BEGIN { exit !(p > 80) }'; then
    echo "FAILED: $name against one process: PSNR $psnr dB (want > 80)"; fail=1
  else
    echo "$name: PSNR $psnr dB against one process"
  fi
  took "$name"
done
# An opaque sphere in the volume (--geometry sphere), drawn by every
# process: the distributed rays stop at it per pixel, as one process's do.
if "$renderer" "${common[@]}" --geometry sphere --output "$temp/sphere-one" > "$temp/sphere-one.log" 2>&1 &&
  timeout --kill-after=10 120 "$mpiexec" --allow-run-as-root --oversubscribe -np 2 \
    "$renderer" "${common[@]}" --geometry sphere --output "$temp/sphere-np2" > "$temp/sphere-np2.log" 2>&1; then
  psnr=$("$compare" --reference "$temp/sphere-one.exr" --image "$temp/sphere-np2.exr" | sed -n 's/^psnr-db: //p')
  hidden=$("$compare" --reference "$temp/one.exr" --image "$temp/sphere-np2.exr" | sed -n 's/^psnr-db: //p')
  if ! grep -q "^intermixed-geometry: 1" "$temp/sphere-np2.log"; then
    echo "FAILED: the sphere on 2 processes was not intermixed"; fail=1
  elif ! awk -v p="$psnr" -v h="$hidden" 'BEGIN { exit !(p > 80 && h < 60) }'; then
    echo "FAILED: the sphere on 2 processes: PSNR $psnr dB against one process with it (want > 80), $hidden dB against none (want < 60)"; fail=1
  else
    echo "sphere on 2 processes: PSNR $psnr dB against one process with it, $hidden dB against the volume alone"
  fi
else
  echo "FAILED: the sphere did not render"; tail -5 "$temp"/sphere-*.log; fail=1
fi
took "sphere"
# A raw volume, read by slices: the cranium CT as raw int16 (when the build
# extracted it) with the cranium scene's camera and transfer function.
raw=$(dirname "$renderer")/../Data/cranium-int16-256x256x108.raw
if [ -f "$raw" ]; then
  sed -e "s|\"file\": \"[^\"]*\"|\"file\": \"$raw\"|" \
      -e 's|"format": "inv3"|"format": "raw", "type": "int16", "dims": [256, 256, 108], "spacing": [0.957, 0.957, 1.5]|' \
      "$scenes/cranium.json" > "$temp/cranium-raw.json"
  raw_common=(--scene-file "$temp/cranium-raw.json" --size 96x96)
  if "$renderer" "${raw_common[@]}" --output "$temp/raw-one" > "$temp/raw-one.log" 2>&1 &&
    timeout --kill-after=10 120 "$mpiexec" --allow-run-as-root --oversubscribe -np 3 \
      "$renderer" "${raw_common[@]}" --output "$temp/raw-np3" > "$temp/raw-np3.log" 2>&1; then
    psnr=$("$compare" --reference "$temp/raw-one.exr" --image "$temp/raw-np3.exr" | sed -n 's/^psnr-db: //p')
    if awk -v p="$psnr" 'BEGIN { exit !(p > 80) }'; then
      echo "raw slices on 3 processes: PSNR $psnr dB against one process"
    else
      echo "FAILED: raw slices on 3 processes: PSNR $psnr dB (want > 80)"; fail=1
    fi
  else
    echo "FAILED: the raw scene did not render"; tail -5 "$temp"/raw-*.log; fail=1
  fi
  took "raw slices"
fi
# Stored patches: 2 processes partition the volume and write the patches
# with their metadata; 3 processes then render from them, each reading the
# metadata and its own patches only; the image is the single-process one.
patches="$temp/patches/engine.patches.json"
mkdir -p "$temp/patches"
# Writing 2304 patches (each fsynced) takes 68 s under two busy loops on
# both cores, and over 120 s with a third job: a hang still ends at 300 s.
if timeout --kill-after=10 300 "$mpiexec" --allow-run-as-root --oversubscribe -np 2 \
    "$renderer" "${common[@]}" --partition paper --partition-patch-size 16 \
    --write-patches "$patches" --output "$temp/write" > "$temp/write.log" 2>&1 &&
  timeout --kill-after=10 300 "$mpiexec" --allow-run-as-root --oversubscribe -np 3 \
    "$renderer" "${common[@]}" --patches "$patches" --partition lpt \
    --output "$temp/stored" > "$temp/stored.log" 2>&1; then
  total=$(sed -n 's/^patches: //p' "$temp/stored.log")
  most=$(sed -n 's/^patches-read-per-process-max: //p' "$temp/stored.log")
  psnr=$("$compare" --reference "$temp/one.exr" --image "$temp/stored.exr" | sed -n 's/^psnr-db: //p')
  if [ -z "$total" ] || [ -z "$most" ] || ! awk -v m="$most" -v t="$total" 'BEGIN { exit !(m > 0 && m < t) }'; then
    echo "FAILED: stored patches: each process should read a share ($most of $total)"; fail=1
  elif ! awk -v p="$psnr" 'BEGIN { exit !(p > 80) }'; then
    echo "FAILED: stored patches on 3 processes: PSNR $psnr dB (want > 80)"; fail=1
  else
    echo "stored patches on 3 processes: at most $most of $total read by one, PSNR $psnr dB against one process"
  fi
else
  echo "FAILED: writing or rendering stored patches"; tail -n 5 "$temp/write.log" "$temp/stored.log"; fail=1
fi
took "stored patches"
timeout --kill-after=10 60 "$mpiexec" --allow-run-as-root --oversubscribe -np 2 \
  "$renderer" "${common[@]}" --patches "$temp/patches/absent.patches.json" \
  --output "$temp/absent" > "$temp/absent.log" 2>&1
status=$?
if [ $status -eq 0 ] || [ $status -eq 124 ] || ! grep -q "absent.patches.json" "$temp/absent.log"; then
  echo "FAILED: missing patch metadata under mpiexec: exit $status"; tail -5 "$temp/absent.log"; fail=1
fi
# A volume no process can read: every process stops with the error, none
# waits for the others (the timeout catches a hang).
sed 's|"file": "[^"]*"|"file": "/nonexistent/volume.zfp"|' "$scenes/engine.json" > "$temp/missing.json"
timeout --kill-after=10 60 "$mpiexec" --allow-run-as-root --oversubscribe -np 2 \
  "$renderer" --scene-file "$temp/missing.json" --output "$temp/missing" > "$temp/missing.log" 2>&1
status=$?
if [ $status -eq 0 ] || [ $status -eq 124 ] || ! grep -q "/nonexistent/volume.zfp" "$temp/missing.log"; then
  echo "FAILED: a missing volume under mpiexec: exit $status"; tail -5 "$temp/missing.log"; fail=1
fi
took "bad input"
[ $fail -eq 0 ] && echo "passed"
exit $fail
