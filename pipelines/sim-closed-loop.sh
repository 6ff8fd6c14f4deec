#!/bin/sh
# The whole system on a simulated pan-tilt camera: the head of pantiltsimsrc is served
# on a loopback port speaking Pelco-D and driven by pantiltsink, exactly as hardware.
# The ball passes by while the lights go off (the paper's hard case).
#
#   pipelines/sim-closed-loop.sh [OUT_DIR]
#
# Environment (all optional): MODEL (learned model; learned from the simulator first
# when absent), FRAMES (default 450 = 15 s at 30 fps), WIDTH/HEIGHT (640x480),
# SCENARIO (pass-by | approach | figure-eight | static), LIGHTING (lights-off | steady |
# temperature-sweep | flicker), EVENT_TIME (s, 6), PROTOCOL (pelco-d), LIVE (true),
# CLASSIFIER (bayes, or a baseline: gray-world), REPORT_ARGS (extra colorservo-report
# arguments, e.g. --check with bounds: the end-to-end test uses that).
# Writes OUT_DIR (default out/sim): annotated.mp4, telemetry.csv, truth.csv,
# tracking-error.png, commands.png, distance.png, summary.txt, model.csm.
set -eu
. "$(dirname "$0")/env.sh"
OUT=${1:-$CS_SRC/out/sim}
FRAMES=${FRAMES:-450}
WIDTH=${WIDTH:-640}
HEIGHT=${HEIGHT:-480}
SCENARIO=${SCENARIO:-pass-by}
LIGHTING=${LIGHTING:-lights-off}
EVENT_TIME=${EVENT_TIME:-6}
PROTOCOL=${PROTOCOL:-pelco-d}
LIVE=${LIVE:-true}
HFOV=60
mkdir -p "$OUT"

MODEL=${MODEL:-$OUT/model.csm}
if [ ! -f "$MODEL" ]; then
  echo "== learning the ball's colour model from the simulator (light sweeping 3000-7500 K)"
  # The ball rests at the image centre; its centre patch is learned over 10 s of a
  # lamp colour-temperature sweep, so the model holds several lighting conditions.
  cx=$((WIDTH / 2 - 8)); cy=$((HEIGHT / 2 - 8))
  gst-launch-1.0 -q pantiltsimsrc is-live=false num-buffers=300 scenario=static \
      lighting=temperature-sweep event-time=0 protocol=none width="$WIDTH" height="$HEIGHT" \
      hfov=$HFOV seed=7 \
    ! colorclassify learn=true learn-region="$cx,$cy,16,16" learn-frames=240 \
      model="$MODEL" message-interval=0 \
    ! fakesink
  [ -f "$MODEL" ] || { echo "learning did not write $MODEL" >&2; exit 1; }
fi

PORT=${PORT:-$(free_port)}
echo "== closed loop: $SCENARIO, lights $LIGHTING at ${EVENT_TIME}s, $PROTOCOL on 127.0.0.1:$PORT"
gst-launch-1.0 -e pantiltsimsrc is-live="$LIVE" num-buffers="$FRAMES" scenario="$SCENARIO" \
    lighting="$LIGHTING" event-time="$EVENT_TIME" protocol="$PROTOCOL" port="$PORT" \
    width="$WIDTH" height="$HEIGHT" hfov=$HFOV ground-truth="$OUT/truth.csv" \
  ! windowcrop \
  ! colorclassify model="$MODEL" update=true display=overlay message-interval=0 \
  ! targetservo name=servo target-diameter=0.2 hfov=$HFOV telemetry="$OUT/telemetry.csv" \
      message-interval=0 \
  ! videoconvert ! openh264enc bitrate=2000000 ! h264parse ! mp4mux \
  ! filesink location="$OUT/annotated.mp4" \
  servo.control ! queue max-size-buffers=2 leaky=downstream \
  ! pantiltsink device="tcp://127.0.0.1:$PORT" protocol="$PROTOCOL" query-rate=30

echo "== report"
$PY "$CS_TOOLS/colorservo-report.py" "$OUT/telemetry.csv" --truth "$OUT/truth.csv" \
    --width "$WIDTH" --height "$HEIGHT" --skip 2 --out "$OUT" ${REPORT_ARGS:-} \
    > "$OUT/summary.txt" || status=$?
cat "$OUT/summary.txt"
echo "== results in $OUT: annotated.mp4, telemetry.csv, truth.csv, *.png, summary.txt"
exit ${status:-0}
