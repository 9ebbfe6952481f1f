#!/usr/bin/env bash
# The study's command-line tools on a tiny scene (a few seconds, no X
# display): apvReference writes its OpenEXR file and JSON sidecar (and no
# temporary file), halves its step until the RMS change is below the
# target and says when it is not reached;
# apvCompareImages gives an infinite PSNR and no shift for identical images
# and fails cleanly on a bad file.
# Usage: test-study-tools.sh APVREFERENCE APVCOMPAREIMAGES TEMPORARY_DIR
set -euo pipefail
reference=$1 compare=$2 temporary=$3/study-tools
rm -rf "$temporary"
mkdir -p "$temporary"
fail() { echo "FAILED: $*"; exit 1; }
value() { sed -n "s/^$1: //p" "$2"; }

cat >"$temporary/tiny.json" <<'JSON'
{"volume": {"format": "marschner-lobb", "dims": [24, 24, 24], "type": "float32"},
 "image_size": [24, 20],
 "camera": {"position": [-2.8666, -4.7777, 3.5037], "focal_point": [0, 0, 0],
   "view_up": [0, 0, 1], "view_angle": 30, "clipping_range": [4.5, 8.7]},
 "transfer_function": {"scalar_opacity_unit_distance": 0.05,
   "opacity_points": [[0.0, 0.0], [0.42, 0.0], [0.5, 0.15], [0.58, 0.0], [0.9, 0.03]],
   "color_points": [[0.0, 0.1, 0.2, 0.9], [0.5, 0.95, 0.9, 0.8], [1.0, 0.9, 0.2, 0.1]]}}
JSON

"$reference" --scene-file "$temporary/tiny.json" --output "$temporary/out/ref" --threads 2 \
  --target-rms 1e-5 --max-levels 5 >"$temporary/ref.txt"
cat "$temporary/ref.txt"
[ -s "$temporary/out/ref.exr" ] || fail "no ref.exr"
[ -s "$temporary/out/ref.json" ] || fail "no ref.json"
[ "$(value image "$temporary/ref.txt")" = 24x20 ] || fail "image size"
[ "$(value converged "$temporary/ref.txt")" = yes ] || fail "halving converges on a tiny scene"
levels=$(grep -c '^level-[0-9]*-rms-change:' "$temporary/ref.txt")
h=$(value reference-step-voxels "$temporary/ref.txt")
awk -v h="$h" -v n="$levels" 'BEGIN { exit !(h == 0.0625 / 2 ^ n) }' || fail "h $h after $n halvings"
last=$(grep '^level-[0-9]*-rms-change:' "$temporary/ref.txt" | tail -1 | sed 's/.*: //')
[ "$(value convergence-rms "$temporary/ref.txt")" = "$last" ] || fail "convergence-rms is the last level's"
grep -q '"converged": true' "$temporary/out/ref.json" || fail "sidecar lacks convergence"
if ls -A "$temporary/out" | grep -q tmp; then fail "a temporary file was left"; fi

# An unreachable target: the tool says so after its levels.
"$reference" --scene-file "$temporary/tiny.json" --output "$temporary/out/strict" --threads 2 \
  --step-voxels 0.5 --target-rms 1e-12 --max-levels 3 >"$temporary/strict.txt"
[ "$(value converged "$temporary/strict.txt")" = no ] || fail "1e-12 cannot be reached"
grep -q '^convergence-warning:' "$temporary/strict.txt" || fail "no convergence warning"
grep -q '^level-3-rms-change:' "$temporary/strict.txt" || fail "not every level reported"
[ "$(value reference-step-voxels "$temporary/strict.txt")" = 0.125 ] || fail "three levels"

# A bad scene: an error, no output.
if "$reference" --scene-file "$temporary/missing.json" --output "$temporary/out/bad" 2>/dev/null; then
  fail "a missing scene file must fail"
fi
[ ! -e "$temporary/out/bad.exr" ] || fail "output written for a bad scene"

"$compare" --reference "$temporary/out/ref.exr" --image "$temporary/out/ref.exr" --shift-search 2 \
  >"$temporary/same.txt"
cat "$temporary/same.txt"
[ "$(value psnr-db "$temporary/same.txt")" = inf ] || fail "identical images: PSNR inf"
[ "$(value best-shift "$temporary/same.txt")" = "0 0" ] || fail "identical images: no shift"
"$compare" --reference "$temporary/out/ref.exr" --image "$temporary/out/strict.exr" \
  >"$temporary/coarse.txt"
psnr=$(value psnr-db "$temporary/coarse.txt")
awk -v p="$psnr" 'BEGIN { exit !(p > 40 && p < 200) }' || fail "1/8 voxel against 1/32: $psnr dB"
if "$compare" --reference "$temporary/out/ref.exr" --image "$temporary/tiny.json" 2>/dev/null; then
  fail "a file that is no image must fail"
fi
echo "study tools: ok"
