#!/bin/sh
# End-to-end: the simulated closed loop (pipelines/sim-closed-loop.sh) at 320x240 for
# 10 s, the ball passing by while the lights go off at 5 s, in a room whose window
# keeps a daylight patch lit (pipelines/sim-closed-loop.sh's defaults).
#   sim-loop.sh bayes       our classifier: must keep the target centred, not lose it
#                           for more than 15 frames in a row (0.5 s), engage the
#                           adaptive phase and estimate the distance within 10 %.
#   sim-loop.sh gray-world  gray-world + fixed threshold instead (colorclassify
#                           method=gray-world) through a harder lights-off: only 30 %
#                           of the ambient stays on the ball (OFF_AMBIENT=0.3, the
#                           lamp's inter-reflected share goes with it), ~8x dimmer;
#                           must lose most (>= 60 %) of the frames from 5.5 s on (its
#                           HSV V range, tuned in the lamp's light, no longer holds).
# Measured (320x240, seed defaults): in the default scenario both methods keep the
# ball (0 % lost after 5.5 s). With OFF_AMBIENT=0.3 gray-world loses 100 % — and so
# does ours (bayes, 100 %) with the default sensor noise: the ball's weak G and B
# channels fall to ~16 counts, where sensor noise spreads l1l2l3 far beyond the
# covariance learned at lamp-lit levels. With NOISE=0 ours keeps it (0 % lost, RMS
# 1.9 px, distance 3 %) while gray-world still loses 100 %; NOISE=0.25 keeps it with
# a 12.5 % distance error. So this is not yet the Fig. 17 comparison: ours must
# first cope with dark, noisy pixels.
set -eu
method=$1
src=${CS_SOURCE_ROOT:?}
out=${CS_BUILD_ROOT:?}/e2e-$method
rm -rf "$out"
mkdir -p "$out"
export FRAMES=300 WIDTH=320 HEIGHT=240 EVENT_TIME=5 LIVE=true CLASSIFIER=$method
export MODEL="$out/model.csm"
case $method in
  bayes)
    export REPORT_ARGS="--check --max-rms 12 --max-lost-run 15 --max-dist-err 0.10 \
      --lost-after 5.5 \
      --require-adaptive"
    exec "$src/pipelines/sim-closed-loop.sh" "$out" ;;
  gray-world)
    export OFF_AMBIENT=0.3
    export REPORT_ARGS="--lost-after 5.5 --check-lost-after 0.6"
    exec "$src/pipelines/sim-closed-loop.sh" "$out" ;;
  *) echo "usage: sim-loop.sh bayes|gray-world" >&2; exit 2 ;;
esac
