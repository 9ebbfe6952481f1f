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
alone=$out

sed 's/"view_up"/"view_upp"/' "$scenes/engine.json" > "$temp/bad-scene.json"
out=$("$renderer" --scene-file "$temp/bad-scene.json" --output "$temp/typo" 2>&1)
status=$?
if [ $status -ne 1 ] || ! echo "$out" | grep -q "camera.view_up"; then
  echo "FAILED: a scene without camera.view_up gave exit $status: $out"; fail=1
fi
if ls "$temp"/typo.* >/dev/null 2>&1; then
  echo "FAILED: a bad scene wrote an image"; fail=1
fi
# --geometry sphere: an opaque sphere in the volume's centre, intermixed per
# pixel (the mapper reads the depth buffer; without it, it does not), a
# different image; fixed point renders it too. A bad value is a usage error.
echo "$alone" | grep -q "^intermixed-geometry: 0$" ||
  { echo "FAILED: a volume alone reported intermixed geometry"; fail=1; }
[ -s "$temp/engine.png" ] && cp "$temp/engine.png" "$temp/engine-alone.png"
for mapper in apv fixedpoint; do
  out=$("$renderer" --scene-file "$scenes/engine.json" --size 64x48 --threads 1 --mapper $mapper \
    --geometry sphere --output "$temp/sphere-$mapper" 2>&1)
  status=$?
  if [ $status -ne 0 ] || [ ! -s "$temp/sphere-$mapper.png" ]; then
    echo "FAILED: --geometry sphere with --mapper $mapper (exit $status): $out"; fail=1
  fi
done
out=$("$renderer" --scene-file "$scenes/engine.json" --size 64x48 --threads 1 --geometry sphere \
  --output "$temp/sphere-apv" 2>&1)
echo "$out" | grep -q "^intermixed-geometry: 1$" ||
  { echo "FAILED: --geometry sphere: the depth buffer was not read: $out"; fail=1; }
cmp -s "$temp/engine-alone.png" "$temp/sphere-apv.png" &&
  { echo "FAILED: --geometry sphere drew the image of the volume alone"; fail=1; }
out=$("$renderer" --scene-file "$scenes/engine.json" --geometry cube --output "$temp/cube" 2>&1)
status=$?
if [ $status -ne 2 ] || ! echo "$out" | grep -q -- "--geometry takes none or sphere, got 'cube'"; then
  echo "FAILED: --geometry cube gave exit $status: $out"; fail=1
fi

[ $fail -eq 0 ] && echo "passed"
exit $fail
