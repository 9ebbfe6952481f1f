#!/usr/bin/env bash
# apvRenderVolume --scene-file: a good scene writes its PNG and EXR and
# prints its figures; a bad one exits 1 with an error naming the key, and
# writes no image. Usage: test-render-volume.sh RENDERER SCENES_DIR TEMP_DIR
set -u
renderer=$1 scenes=$2 temp=$3/render-volume
rm -rf "$temp" && mkdir -p "$temp"
fail=0

out=$("$renderer" --scene-file "$scenes/engine.json" --size 64x48 --threads 1 --output "$temp/engine" 2>&1)
status=$?
if [ $status -ne 0 ] || [ ! -s "$temp/engine.png" ] || [ ! -s "$temp/engine.exr" ]; then
  echo "FAILED: engine.json did not render (exit $status): $out"; fail=1
fi
for key in samples table-build-seconds-first-frame render-seconds-median peak-resident-mb; do
  echo "$out" | grep -q "^$key: " || { echo "FAILED: no '$key' printed"; fail=1; }
done

sed 's/"view_up"/"view_upp"/' "$scenes/engine.json" > "$temp/bad-scene.json"
out=$("$renderer" --scene-file "$temp/bad-scene.json" --output "$temp/typo" 2>&1)
status=$?
if [ $status -ne 1 ] || ! echo "$out" | grep -q "camera.view_up"; then
  echo "FAILED: a scene without camera.view_up gave exit $status: $out"; fail=1
fi
if ls "$temp"/typo.* >/dev/null 2>&1; then
  echo "FAILED: a bad scene wrote an image"; fail=1
fi
[ $fail -eq 0 ] && echo "passed"
exit $fail
