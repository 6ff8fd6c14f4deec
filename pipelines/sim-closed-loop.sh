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
# temperature-sweep | flicker), EVENT_TIME (s, 6), OFF_AMBIENT (1: the share of the
# room's diffuse light left on the ball once the lamp is off — in a real room part of
# it was the lamp's light bounced off the room; 0.3 leaves the ball ~8x dimmer),
# WINDOW_INTENSITY (0.8: a daylight beam through a window in the left wall lights a
# patch of the floor and far wall, never the ball, and stays on, so the scene's mean
# no longer follows the light on the ball; 0 = no window), WINDOW (its illuminant,
# D50), NOISE (sensor noise scale, 1), SEED (the closed loop's sensor-noise seed, 1;
# learning always uses seed 7), PROTOCOL (pelco-d), LIVE (true),
# CLASSIFIER (bayes, or a baseline: gray-world), NOISE_SIGMA (colorclassify
# noise-sigma: the sensor noise, 8-bit code values at mid-grey, propagated into the
# colour likelihoods; default the element's, 2.4 = this simulator at NOISE=1), REPORT_ARGS (extra colorservo-report
# arguments, e.g. --check with bounds: the end-to-end test uses that).
# Writes OUT_DIR (default out/sim): annotated.mp4, telemetry.csv, truth.csv,
# tracking-error.png, commands.png, distance.png, summary.txt, model.csm. The CSVs and
# the (fragmented) mp4 survive a kill; Ctrl-C (SIGINT) stops cleanly.
set -eu
. "$(dirname "$0")/env.sh"
OUT=${1:-$CS_SRC/out/sim}
FRAMES=${FRAMES:-450}
WIDTH=${WIDTH:-640}
HEIGHT=${HEIGHT:-480}
SCENARIO=${SCENARIO:-pass-by}
LIGHTING=${LIGHTING:-lights-off}
EVENT_TIME=${EVENT_TIME:-6}
OFF_AMBIENT=${OFF_AMBIENT:-1}
WINDOW_INTENSITY=${WINDOW_INTENSITY:-0.8}
WINDOW=${WINDOW:-D50}
NOISE=${NOISE:-1}
SEED=${SEED:-1}
PROTOCOL=${PROTOCOL:-pelco-d}
LIVE=${LIVE:-true}
HFOV=60
mkdir -p "$OUT"

MODEL=${MODEL:-$OUT/model.csm}
if [ ! -f "$MODEL" ]; then
  echo "== learning the ball's colour model from the simulator"
  # The ball rests at the image centre under the room's light (FL2 lamp + daylight
  # ambient), then while the lamp's colour temperature sweeps 3000-7500 K; the frames
  # go to PNG files and colorservo-learn learns from a patch at the centre (the 0.2 m
  # ball 3 m away is 2r = WIDTH/17 px across: a WIDTH/40 px square stays inside it).
  # The lights-off light itself is never shown while learning.
  frames="$OUT/learn-frames"
  rm -rf "$frames"; mkdir -p "$frames"
  for pass in "steady 0 90" "temperature-sweep 90 240"; do
    set -- $pass
    gst-launch-1.0 -q pantiltsimsrc is-live=false num-buffers="$3" scenario=static \
        lighting="$1" event-time=0 protocol=none width="$WIDTH" height="$HEIGHT" \
        hfov=$HFOV seed=7 window="$WINDOW" window-intensity="$WINDOW_INTENSITY" noise="$NOISE" \
      ! videoconvert ! pngenc compression-level=1 \
      ! multifilesink location="$frames/%05d.png" index="$2"
  done
  side=$((WIDTH / 40)); x=$(((WIDTH - side) / 2)); y=$(((HEIGHT - side) / 2))
  colorservo-learn --region "$x,$y,$side,$side" -o "$MODEL" "$frames/%05d.png"
  rm -rf "$frames"
fi

PORT=${PORT:-$(free_port)}
rm -f "$OUT/telemetry.csv"
trap cs_progress_stop EXIT
cs_progress_start "$OUT/telemetry.csv" "$FRAMES"
echo "== closed loop: $SCENARIO, lights $LIGHTING at ${EVENT_TIME}s (ambient x$OFF_AMBIENT" \
  "while off, window $WINDOW_INTENSITY), $PROTOCOL on 127.0.0.1:$PORT"
gst-launch-1.0 -q -e pantiltsimsrc is-live="$LIVE" num-buffers="$FRAMES" scenario="$SCENARIO" \
    lighting="$LIGHTING" event-time="$EVENT_TIME" off-ambient="$OFF_AMBIENT" \
    window="$WINDOW" window-intensity="$WINDOW_INTENSITY" noise="$NOISE" seed="$SEED" \
    protocol="$PROTOCOL" port="$PORT" width="$WIDTH" height="$HEIGHT" hfov=$HFOV ground-truth="$OUT/truth.csv" \
  ! windowcrop \
  ! colorclassify model="$MODEL" method="${CLASSIFIER:-bayes}" update=true display=overlay \
      message-interval=0 ${NOISE_SIGMA:+noise-sigma=$NOISE_SIGMA} \
  ! targetservo name=servo target-diameter=0.2 hfov=$HFOV telemetry="$OUT/telemetry.csv" \
      message-interval=0 \
  ! videoconvert ! $CS_ENCODER ! $CS_MP4OUT \
      location="$OUT/annotated.mp4" \
  servo.control ! queue max-size-buffers=2 leaky=downstream \
  ! pantiltsink device="tcp://127.0.0.1:$PORT" protocol="$PROTOCOL" query-rate=30

cs_progress_stop
echo "== report"
$PY "$CS_TOOLS/colorservo-report.py" "$OUT/telemetry.csv" --truth "$OUT/truth.csv" \
    --width "$WIDTH" --height "$HEIGHT" --skip 2 --out "$OUT" ${REPORT_ARGS:-} \
    > "$OUT/summary.txt" || status=$?
cat "$OUT/summary.txt"
echo "== results in $OUT: annotated.mp4, telemetry.csv, truth.csv, *.png, summary.txt"
exit ${status:-0}
