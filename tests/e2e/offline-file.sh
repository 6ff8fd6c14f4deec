#!/bin/sh
# End-to-end: the offline pipeline over a real mp4 (a tennis ball thrown in front of a
# dark board, from Debian's python3-mecavideo; skipped when it cannot be fetched).
# The telemetry must have one row per decoded frame and the ball must be found in most
# of the frames where it flies across the board.
set -eu
src=${CS_SOURCE_ROOT:?}
out=${CS_BUILD_ROOT:?}/e2e-offline
samples=$("$src/scripts/fetch-samples.sh" 2>/dev/null) || { echo "no sample video: skip"; exit 77; }
rm -rf "$out"
"$src/pipelines/offline-file.sh" "$src/$samples/balle-jbart.mp4" "$out"
test -s "$out/annotated.mp4" || { echo "FAIL: no annotated video"; exit 1; }
/usr/bin/python3 - "$out/telemetry.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
# Frames 10..45: the ball flies across the dark board, in full view (see the video).
flight = rows[10:46]
found = [r for r in flight if r["lost"] == "0"]
print(f"rows {len(rows)}; ball found in {len(found)}/{len(flight)} flight frames")
ok = len(rows) > 100 and len(found) >= 0.8 * len(flight)
# Where found, the ball is where it flies: a band across the board (y 340..390 px).
ys = [float(r["target_y"]) for r in found]
ok = ok and all(330 <= y <= 400 for y in ys)
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
