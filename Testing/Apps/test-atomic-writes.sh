#!/usr/bin/env bash
# Nothing lost on a failed write (issue 12, section 3), through the command
# line, which writes every kind of file the renderer writes: the PNG, the
# OpenEXR image, the patch report (CSV), and stored patches (the .vti
# patch files, the .vtpd collection and the JSON patch index).
#
# Two failures, each against files a first run wrote:
# - an unwritable folder: the output path's folder is a regular file (the
#   tests run as root, for whom permissions do not fail a write);
# - a short write: a file-size limit (ulimit -f, with SIGXFSZ ignored so
#   that write() fails with EFBIG, as it does on a full disk) below the size
#   of the file being written: the patch files, the PNG, the EXR, the patch
#   index and the patch report, each alone.
# Each must exit non-zero with an error naming the path, leave the first
# run's files byte for byte, and leave no temporary file behind.
#
# Usage: test-atomic-writes.sh RENDERER TEMP_DIR
set -u
renderer=$1 temp=$2/atomic-writes scratch=$2/atomic-writes-scratch
rm -rf "$temp" "$scratch" && mkdir -p "$temp" "$scratch"
fail=0
scene=(--scene ml --points 24 --size 64x64 --threads 1)

# The first run: every kind of file, from adaptive sampling.
out=$("$renderer" "${scene[@]}" --output "$temp/image" --patch-report "$temp/report.csv" \
  --partition paper --write-patches "$temp/patches.json" 2>&1)
if [ $? -ne 0 ]; then
  echo "FAILED: the first run did not write its files: $out"
  exit 1
fi
snapshot() { (cd "$temp" && find . -type f | sort | xargs md5sum); }
before=$(snapshot)
for f in image.png image.exr report.csv patches.json patches.vtpd; do
  [ -s "$temp/$f" ] || { echo "FAILED: the first run wrote no $f"; fail=1; }
done
ls "$temp"/patches_*.vti >/dev/null 2>&1 || { echo "FAILED: the first run wrote no patch file"; fail=1; }

# expect_failure NAME PATH_IN_ERROR COMMAND...: exit non-zero, an error
# that names the path, the first run's files as they were, no temporary.
expect_failure() {
  local name=$1 path=$2
  shift 2
  local output status bad=0
  output=$("$@" 2>&1)
  status=$?
  if [ $status -eq 0 ]; then
    echo "FAILED: $name: the write did not fail"; bad=1
  elif ! echo "$output" | grep -qF "$path"; then
    echo "FAILED: $name: no error names '$path': $output"; bad=1
  fi
  local after
  after=$(snapshot)
  if [ "$after" != "$before" ]; then
    echo "FAILED: $name: the files changed:"
    diff <(echo "$before") <(echo "$after") | head -10
    bad=1
  fi
  if [ $bad -eq 0 ]; then
    echo "ok: $name (exit $status): $(echo "$output" | grep -m1 -F "$path" | sed 's/\x1b\[[0-9;]*m//g' | cut -c1-200)"
  fi
  fail=$((fail | bad))
}

# A second run renders differently (uniform sampling), so that a file
# overwritten in place, even in part, would differ from the first run's.
second=("${scene[@]}" --sampling uniform)
blocker="$temp/not-a-folder"
echo "a file" > "$blocker"
before=$(snapshot)

expect_failure "image into an unwritable folder" "$blocker/image" \
  "$renderer" "${second[@]}" --output "$blocker/image"
# (Its image goes elsewhere: the image is written before the report.)
expect_failure "patch report into an unwritable folder" "$blocker/report.csv" \
  "$renderer" "${second[@]}" --output "$scratch/image" --patch-report "$blocker/report.csv" \
  --partition paper
expect_failure "patches into an unwritable folder" "$blocker/patches" \
  "$renderer" "${second[@]}" --partition paper --write-patches "$blocker/patches.json"

# Short writes. The patch files come first (about 19 KB here): a 1 KiB
# limit fails the first of them. The PNG (a few KB) comes before the EXR
# (tens of KB): a 1 KiB limit fails the PNG, and a limit between their
# sizes fails the EXR after the PNG is replaced whole.
limited() { (trap '' XFSZ; ulimit -f "$1"; shift; exec "$@"); }
expect_failure "patch files cut short" "$temp/patches" \
  limited 1 "$renderer" "${second[@]}" --partition paper --write-patches "$temp/patches.json"
expect_failure "PNG cut short" "$temp/image.png" \
  limited 1 "$renderer" "${second[@]}" --output "$temp/image"
# The small files, each cut short alone. A run of finer patches (4 cells)
# with a tiny image: every patch file and both images stay under 4 KiB,
# while the patch index (JSON, written before the collection) and the
# report (CSV) are tens of KB. So a 4 KiB limit fails the index after the
# patch files were written (they must go again), and without patches, the
# report after the image. (The .vtpd collection, written last, through
# the same atomic write, is not smaller than the index: no limit fails it
# alone here; Render.TestPatchMetadataWrites cuts it short on its own.)
small=(--scene ml --points 24 --size 16x16 --threads 1 --sampling uniform --partition paper
  --partition-patch-size 4)
expect_failure "patch index (JSON) cut short" "$temp/patches.json" \
  limited 4 "$renderer" "${small[@]}" --output "$scratch/small" --write-patches "$temp/patches.json"
expect_failure "patch report (CSV) cut short" "$temp/report.csv" \
  limited 4 "$renderer" "${small[@]}" --output "$scratch/small" --patch-report "$temp/report.csv"

png=$(stat -c %s "$temp/image.png") exr=$(stat -c %s "$temp/image.exr")
blocks=$(((png + 1023) / 1024 + 1))
if [ $((blocks * 1024)) -lt "$exr" ]; then
  # The PNG of the second run is written whole (it fits), then the EXR
  # fails: only the EXR must be the first run's.
  output=$(limited "$blocks" "$renderer" "${second[@]}" --output "$temp/image" 2>&1)
  status=$?
  if [ $status -eq 0 ] || ! echo "$output" | grep -qF "$temp/image.exr"; then
    echo "FAILED: EXR cut short: exit $status, no error naming the EXR: $output"; fail=1
  fi
  exr_before=$(echo "$before" | grep ' ./image.exr$')
  exr_after=$(cd "$temp" && md5sum ./image.exr)
  [ "$exr_before" = "$exr_after" ] || { echo "FAILED: EXR cut short: the EXR changed"; fail=1; }
  left=$(ls "$temp" | grep -vE '^(image\.(png|exr)|report\.csv|patches(\.json|\.vtpd|_.*\.vti)|not-a-folder)$')
  [ -z "$left" ] || { echo "FAILED: EXR cut short: a temporary file was left: $left"; fail=1; }
  echo "EXR cut short (exit $status): $(echo "$output" | grep -m1 -F "$temp/image.exr" | cut -c1-200)"
else
  echo "FAILED: the EXR ($exr bytes) is not larger than the PNG ($png bytes) by a block"; fail=1
fi
# The .vtpd collection alone: it is written last, after the patches and
# their index are committed, and no size limit fails it first (the index
# is larger). Its target is made a folder, which no file can be renamed
# over: the run fails naming the collection, says the patches and their
# index are written, leaves no temporary, and the folder stays.
collection="$scratch/collection"
mkdir -p "$collection/patches.vtpd"
output=$("$renderer" "${small[@]}" --output "$scratch/small" --write-patches "$collection/patches.json" 2>&1)
status=$?
if [ $status -eq 0 ] || ! echo "$output" | grep -qF "$collection/patches.vtpd" ||
  ! echo "$output" | grep -qF "the patches and their index are written"; then
  echo "FAILED: collection unwritable: exit $status, no error naming it: $output"; fail=1
elif [ ! -d "$collection/patches.vtpd" ] || ls -A "$collection" | grep -q '\.tmp'; then
  echo "FAILED: collection unwritable: the folder changed or a temporary was left"; fail=1
else
  echo "ok: collection unwritable (exit $status): $(echo "$output" | grep -m1 -F "$collection/patches.vtpd" | sed 's/\x1b\[[0-9;]*m//g' | cut -c1-200)"
fi
[ $fail -eq 0 ] && echo "passed"
exit $fail
