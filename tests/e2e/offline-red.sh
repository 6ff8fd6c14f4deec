#!/bin/sh
# End-to-end on a second real video the code was never tuned on: a red ball thrown
# across a lab (balle1-vp9.avi from Debian's python3-mecavideo, 320x240, VP9 in
# AVI; GStreamer 1.22's avidemux does not map VP9, so avi2ivf.py rewrites the stream
# as IVF for ivfparse ! vp9dec). Near-hue clutter: a person's skin and red objects on
# the desks. The ball's path is marked in balle1-vp9-track.txt:
#  1. colorservo-learn learns the model from frames 0-40 with 12 px YOLO boxes;
#  2. colorclassify ! targetservo mode=static over the whole video, full frame and in
#     windowcrop's search window;
#  3. the ball must be found within 10 px of its track in >= 95 % of the held-out
#     frames 41-294 it is in view (issue 12's goal), and never reported in the frames
#     it is out of view.
set -eu
src=${CS_SOURCE_ROOT:?}
out=${CS_BUILD_ROOT:?}/e2e-offline-red
CS_SRC=$src . "$src/pipelines/env.sh"
samples=$("$src/scripts/fetch-samples.sh" 2>/dev/null) || { echo "no sample video: skip"; exit 77; }
for e in ivfparse vp9dec; do
  gst-inspect-1.0 "$e" >/dev/null 2>&1 || { echo "no $e element: skip"; exit 77; }
done
rm -rf "$out"
mkdir -p "$out/learn" "$out/labels"
track="$src/tests/e2e/balle1-vp9-track.txt"
/usr/bin/python3 "$src/tests/e2e/avi2ivf.py" "$src/$samples/balle1-vp9.avi" "$out/ball.ivf"
play="filesrc location=$out/ball.ivf ! ivfparse ! vp9dec ! videoconvert"

# 1. frames 0..40 as PNG with a YOLO box (12 px square) around the marked centre
gst-launch-1.0 -q $play ! video/x-raw,format=RGB ! identity eos-after=41 \
  ! pngenc compression-level=1 ! multifilesink location="$out/learn/%03d.png"
for f in "$out"/learn/*.png; do
  n=$(basename "$f" .png)
  k=$(echo "$n" | sed 's/^0*//'); k=${k:-0}
  line=$(awk -v k="$k" '!/^#/ && $1 == k { print $2, $3 }' "$track")
  if [ -z "$line" ]; then rm "$f"; continue; fi
  echo "$line" | awk '{ printf "0 %.6f %.6f %.6f %.6f\n", $1 / 320, $2 / 240, 12 / 320, 12 / 240 }' \
    > "$out/labels/$n.txt"
done
colorservo-learn --labels "$out/labels" --min-box 8 --min-frames 15 -o "$out/model.csm" \
  "$out/learn"

# 2. full frame, then windowcrop's LMS search window
gst-launch-1.0 -q $play ! video/x-raw,format=RGBx ! colorclassify model="$out/model.csm" \
  ! targetservo mode=static telemetry="$out/full.csv" ! fakesink
gst-launch-1.0 -q $play ! video/x-raw,format=RGBx ! windowcrop \
  ! colorclassify model="$out/model.csm" ! targetservo mode=static \
  telemetry="$out/windowed.csv" ! fakesink

# 3. score against the marked track
/usr/bin/python3 - "$track" "$out/full.csv" "$out/windowed.csv" <<'PY'
import csv, math, sys
track = {}
for line in open(sys.argv[1]):
    if line.startswith("#") or not line.strip():
        continue
    k, x, y = line.split()
    track[int(k)] = (float(x), float(y))
ok = True
for name, path in (("full frame", sys.argv[2]), ("search window", sys.argv[3])):
    rows = list(csv.DictReader(open(path)))
    test = [k for k in sorted(track) if k >= 41 and k < len(rows)]
    hits = sum(1 for k in test if rows[k]["lost"] == "0" and math.hypot(
        float(rows[k]["target_x"]) - track[k][0], float(rows[k]["target_y"]) - track[k][1]) <= 10)
    away = [k for k in range(41, len(rows)) if k not in track]
    ghosts = sum(1 for k in away if rows[k]["lost"] == "0")
    print(f"{name}: rows {len(rows)}; red ball within 10 px of its track in {hits}/{len(test)} "
          f"held-out frames ({100.0 * hits / len(test):.1f} %, goal >= 95 %); reported in "
          f"{ghosts}/{len(away)} frames it is out of view (goal 0)")
    ok = ok and len(rows) >= 290 and len(test) >= 240 and hits >= 0.95 * len(test) and ghosts == 0
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
