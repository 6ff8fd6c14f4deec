#!/bin/sh
# colorservo-learn's progress on a video whose length it can tell (balle-jbart.mp4,
# 255 frames; skipped when the sample cannot be fetched): lines "progress: read N of
# 255 frames (P %), ..., F fps, T s left" at least every 100 frames, then the final
# "frames read 255, used ..." line.
set -eu
src=${CS_SOURCE_ROOT:?}
CS_SRC=$src . "$src/pipelines/env.sh"
samples=$("$src/scripts/fetch-samples.sh" 2>/dev/null) || { echo "no sample video: skip"; exit 77; }
out=${CS_BUILD_ROOT:?}/e2e-learn-progress
rm -rf "$out"; mkdir -p "$out"
colorservo-learn --region 340,260,20,20 -o "$out/m.csm" "$src/$samples/balle-jbart.mp4" \
  2> "$out/err" > /dev/null || true
cat "$out/err"
fail=0
grep -q "^progress: read 100 of 255 frames (39 %), used [0-9]*, .* fps, [0-9]* s left$" "$out/err" \
  || { echo "FAIL: no progress line at frame 100 with total, percentage, fps, time left"; fail=1; }
grep -q "^progress: read 200 of 255 frames (78 %)" "$out/err" \
  || { echo "FAIL: no progress line at frame 200"; fail=1; }
grep -q "^frames read 255, used [0-9]*, grey/unusable [0-9]*, unlabelled 0, [0-9.]* fps$" "$out/err" \
  || { echo "FAIL: no final count line"; fail=1; }
exit $fail
