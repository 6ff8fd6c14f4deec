#!/bin/sh
# Offline processing of a recorded video with a static camera: detect the ball in
# every frame, localise it, and write an annotated video and the telemetry CSV.
#
#   pipelines/offline-file.sh VIDEO [OUT_DIR]
#
# Where the ball's colour model comes from — exactly one of (else an error, exit 2):
#   MODEL=PATH              an existing model (colorservo-learn); never written
#   LEARN_REGION=X,Y,W,H    learn from VIDEO itself, the ball inside that rectangle
#                           (full-frame px) in every frame used
#   LEARN_LABELS=DIR LEARN_IMAGES=DIR   learn from images of your footage with YOLO
#                           label files (colorservo-learn --labels)
#   LEARN_SIM=REFLECTANCE   learn from the simulator (e.g. cc:yellow): only for a ball
#                           of that reflectance under the simulator's lights
# Learning writes OUT_DIR/model.csm; LEARN_ARGS adds colorservo-learn options
# (e.g. "--step 5 --frames 200"). The model carries the colour noise: calibrated from
# labels, or measured on the frames when learning from a region; a measurement that
# fits badly (compressed video) is not stored but recommended (the tool's "use
# colorclassify noise-sigma=S noise-exponent=P" line), and then passed to
# colorclassify. NOISE_SIGMA / NOISE_EXPONENT override either (or set it with MODEL).
# Other settings (optional): DIAMETER (target diameter, m; 0.066 for a tennis ball),
# HFOV (horizontal field of view of the camera, deg; 60), ENCODER (see env.sh),
# DECODER (the elements that decode VIDEO; default decodebin). A frame-threaded
# decoder conceals a damaged stream start differently from run to run; for the same
# frames on every run name a single-threaded one, e.g.
# DECODER="qtdemux ! h264parse ! avdec_h264 max-threads=1" for an H.264 mp4.
# Writes OUT_DIR (default out/offline): annotated.mp4, telemetry.csv, summary.txt
# (colorservo-report: detection rate, position jitter, distance), and model.csm,
# learn.txt when it learned. On any error nothing of this run is left in OUT_DIR.
# Progress (frames, fps, time left) goes to stderr once a second. The CSV and the
# mp4 survive a kill (whole CSV rows, fragmented mp4); Ctrl-C stops cleanly.
set -eu
. "$(dirname "$0")/env.sh"
usage="usage: offline-file.sh VIDEO [OUT_DIR] (with MODEL, LEARN_REGION, LEARN_LABELS+LEARN_IMAGES or LEARN_SIM set)"
VIDEO=${1:?$usage}
OUT=${2:-$CS_SRC/out/offline}
DIAMETER=${DIAMETER:-0.066}
HFOV=${HFOV:-60}
die () { echo "offline-file.sh: $*" >&2; exit 2; }

[ -f "$VIDEO" ] && [ -r "$VIDEO" ] || die "cannot read the video $VIDEO"
sources=0
for v in "${MODEL:-}" "${LEARN_REGION:-}" "${LEARN_LABELS:-}${LEARN_IMAGES:-}" "${LEARN_SIM:-}"; do
  [ -n "$v" ] && sources=$((sources + 1))
done
[ "$sources" = 1 ] || die "set exactly one of MODEL, LEARN_REGION, LEARN_LABELS+LEARN_IMAGES, LEARN_SIM ($usage)"
if [ -n "${MODEL:-}" ]; then
  [ -f "$MODEL" ] || die "MODEL=$MODEL does not exist (learn one with colorservo-learn, or set LEARN_REGION)"
fi
if [ -n "${LEARN_LABELS:-}${LEARN_IMAGES:-}" ]; then
  [ -d "${LEARN_LABELS:-}" ] && [ -d "${LEARN_IMAGES:-}" ] || die "LEARN_LABELS and LEARN_IMAGES must both be directories"
fi

# Everything is made in a scratch folder and moved into OUT only at the end.
mkdir -p "$OUT"
work=$(mktemp -d "$OUT/.offline.XXXXXX")
trap 'cs_progress_stop; rm -rf "$work"' EXIT
trap 'exit 130' INT TERM

if [ -z "${MODEL:-}" ]; then
  model="$work/model.csm"
  if [ -n "${LEARN_SIM:-}" ]; then
    echo "== learning a $LEARN_SIM ball's colour model from the simulator (LEARN_SIM)"
    gst-launch-1.0 -q pantiltsimsrc is-live=false num-buffers=300 scenario=static \
        lighting=temperature-sweep event-time=0 protocol=none width=640 height=480 \
        target-reflectance="$LEARN_SIM" seed=7 \
      ! colorclassify learn=true learn-region=312,232,16,16 learn-frames=240 \
        model="$model" message-interval=0 \
      ! fakesink
  else
    if [ -n "${LEARN_REGION:-}" ]; then
      echo "== learning the ball's colour model from $VIDEO, region $LEARN_REGION"
      set -- --region "$LEARN_REGION" "$VIDEO"
    else
      echo "== learning the ball's colour model from $LEARN_IMAGES, labels $LEARN_LABELS"
      set -- --labels "$LEARN_LABELS" "$LEARN_IMAGES"
    fi
    # shellcheck disable=SC2086
    colorservo-learn ${LEARN_ARGS:-} -o "$model" "$@" | tee "$work/learn.txt"
    # the model carries its colour noise (colorclassify's defaults take it) unless
    # the tool only recommended its estimate
    rec=""
    [ -n "${LEARN_LABELS:-}" ] ||
      rec=$(sed -n 's/.*use colorclassify noise-sigma=\([0-9.]*\) noise-exponent=\([0-9.]*\).*/\1 \2/p' "$work/learn.txt")
    if [ -n "$rec" ]; then
      NOISE_SIGMA=${NOISE_SIGMA:-${rec% *}}
      NOISE_EXPONENT=${NOISE_EXPONENT:-${rec#* }}
    fi
  fi
  [ -s "$model" ] || die "learning wrote no model"
else
  model=$MODEL
fi

echo "== processing $VIDEO${NOISE_SIGMA:+ (noise-sigma=$NOISE_SIGMA${NOISE_EXPONENT:+ noise-exponent=$NOISE_EXPONENT})}"
info=$(cs_video_info "$VIDEO")
cs_progress_start "$work/telemetry.csv" "${info%% *}"
# shellcheck disable=SC2086
gst-launch-1.0 -q -e filesrc location="$VIDEO" ! ${DECODER:-decodebin} ! videoconvert \
  ! video/x-raw,format=RGBx \
  ! colorclassify model="$model" display=overlay message-interval=0 \
      ${NOISE_SIGMA:+noise-sigma=$NOISE_SIGMA} ${NOISE_EXPONENT:+noise-exponent=$NOISE_EXPONENT} \
  ! targetservo mode=static target-diameter="$DIAMETER" hfov="$HFOV" \
      telemetry="$work/telemetry.csv" message-interval=0 \
  ! videoconvert ! $CS_ENCODER ! $CS_MP4OUT location="$work/annotated.mp4"
cs_progress_stop
[ -s "$work/telemetry.csv" ] && [ -s "$work/annotated.mp4" ] || die "the pipeline wrote no results"
rows=$(($(wc -l < "$work/telemetry.csv") - 1))
found=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "lost") c = i; next }
                 $c == 0 { n++ } END { print n + 0 }' "$work/telemetry.csv")
# shellcheck disable=SC2086
set -- $info
$PY "$CS_TOOLS/colorservo-report.py" "$work/telemetry.csv" --static --width "${2:-1}" \
    --height "${3:-1}" > "$work/summary.txt"
cat "$work/summary.txt"
for f in annotated.mp4 telemetry.csv summary.txt model.csm learn.txt; do
  [ -f "$work/$f" ] && mv -f "$work/$f" "$OUT/$f"
done
echo "== $rows frames, target found in $found; results in $OUT: annotated.mp4, telemetry.csv, summary.txt"
