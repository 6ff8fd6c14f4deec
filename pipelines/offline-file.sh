#!/bin/sh
# Offline processing of a recorded video with a static camera: detect the ball in
# every frame, localise it, and write an annotated video and the telemetry CSV.
#
#   pipelines/offline-file.sh VIDEO [OUT_DIR]
#
# Environment (optional): MODEL (a learned model; default: learned from the simulator
# for a yellow ball, REFLECTANCE=cc:yellow), DIAMETER (target diameter, m; 0.066 for a
# tennis ball), HFOV (horizontal field of view of the camera, deg; 60).
# Writes OUT_DIR (default out/offline): annotated.mp4, telemetry.csv. Both survive a
# kill (whole CSV rows, fragmented mp4); Ctrl-C stops cleanly.
set -eu
. "$(dirname "$0")/env.sh"
VIDEO=${1:?usage: offline-file.sh VIDEO [OUT_DIR]}
OUT=${2:-$CS_SRC/out/offline}
DIAMETER=${DIAMETER:-0.066}
HFOV=${HFOV:-60}
REFLECTANCE=${REFLECTANCE:-cc:yellow}
mkdir -p "$OUT"

MODEL=${MODEL:-$OUT/model.csm}
if [ ! -f "$MODEL" ]; then
  echo "== learning a $REFLECTANCE ball's colour model from the simulator"
  gst-launch-1.0 -q pantiltsimsrc is-live=false num-buffers=300 scenario=static \
      lighting=temperature-sweep event-time=0 protocol=none width=640 height=480 \
      target-reflectance="$REFLECTANCE" seed=7 \
    ! colorclassify learn=true learn-region=312,232,16,16 learn-frames=240 \
      model="$MODEL" message-interval=0 \
    ! fakesink
fi

echo "== processing $VIDEO"
gst-launch-1.0 -e filesrc location="$VIDEO" ! decodebin ! videoconvert \
  ! video/x-raw,format=RGBx \
  ! colorclassify model="$MODEL" display=overlay message-interval=0 \
  ! targetservo mode=static target-diameter="$DIAMETER" hfov="$HFOV" \
      telemetry="$OUT/telemetry.csv" message-interval=0 \
  ! videoconvert ! openh264enc ! h264parse ! $CS_MP4OUT location="$OUT/annotated.mp4"
rows=$(($(wc -l < "$OUT/telemetry.csv") - 1))
found=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "lost") c = i; next }
                 $c == 0 { n++ } END { print n + 0 }' "$OUT/telemetry.csv")
echo "== $rows frames, target found in $found; results in $OUT: annotated.mp4, telemetry.csv"
