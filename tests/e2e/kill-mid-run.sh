#!/bin/sh
# End-to-end (issue 15, item 3): a running pipeline killed with SIGTERM, then with
# SIGKILL, leaves files that are usable: telemetry.csv and truth.csv parse
# (colorservo-report reads them whole) and annotated.mp4, written by the muxer the
# pipelines/ scripts use ($CS_MP4OUT, fragmented), decodes to frames.
set -eu
src=${CS_SOURCE_ROOT:?}
BUILD=${BUILD:-$src/build}
CS_SRC=$src
. "$src/pipelines/env.sh"
out=$(mktemp -d /tmp/cs-kill-XXXXXX)
trap 'rm -rf "$out"' EXIT
gst-inspect-1.0 openh264enc > /dev/null 2>&1 || { echo "no openh264enc: skipped"; exit 77; }

for sig in TERM KILL; do
  rm -rf "$out"/*
  # The sim loop's recording chain (without the classifier: the servo sees no target).
  gst-launch-1.0 -e pantiltsimsrc is-live=true protocol=none width=160 height=120 \
      ground-truth="$out/truth.csv" \
    ! targetservo telemetry="$out/telemetry.csv" message-interval=0 \
    ! videoconvert ! openh264enc ! h264parse ! $CS_MP4OUT \
      location="$out/annotated.mp4" > "$out/log" 2>&1 &
  pid=$!
  sleep 3.3
  kill -s "$sig" "$pid"
  wait "$pid" || true
  rows=$(($(wc -l < "$out/telemetry.csv") - 1))
  # the CSVs parse whole
  $PY "$CS_TOOLS/colorservo-report.py" "$out/telemetry.csv" --truth "$out/truth.csv" \
      --width 160 --height 120 --out "$out/report" > "$out/summary" \
    || { echo "FAIL ($sig): the report rejects the CSVs"; cat "$out/summary"; exit 1; }
  # the video decodes
  frames=$(timeout 20 gst-launch-1.0 -v filesrc location="$out/annotated.mp4" ! qtdemux \
      ! h264parse ! openh264dec ! fakesink silent=false 2>/dev/null | grep -c "chain")
  echo "SIG$sig after 3.3 s: $rows telemetry rows, $(wc -c < "$out/annotated.mp4") bytes" \
       "of mp4 decoding to $frames frames"
  [ "$rows" -ge 60 ] || { echo "FAIL ($sig): only $rows rows"; exit 1; }
  [ "$frames" -ge 30 ] || { echo "FAIL ($sig): the mp4 decodes to $frames frames"; exit 1; }
done
echo "PASS"
