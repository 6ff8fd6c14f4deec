#!/bin/sh
# End-to-end: the simulated closed loop (pipelines/sim-closed-loop.sh) at 320x240 for
# 10 s, the ball passing by while the lights go off at 5 s.
#   sim-loop.sh bayes       our classifier: must keep the target centred, not lose it
#                           for more than 15 frames in a row (0.5 s), engage the
#                           adaptive phase and estimate the distance within 10 %.
#   sim-loop.sh gray-world  gray-world + fixed threshold instead (colorclassify
#                           method=gray-world): reports the frames lost after the
#                           lights go off (a comparison run, not a test).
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
      --require-adaptive"
    exec "$src/pipelines/sim-closed-loop.sh" "$out" ;;
  gray-world)
    export REPORT_ARGS="--lost-after 5.5"
    exec "$src/pipelines/sim-closed-loop.sh" "$out" ;;
  *) echo "usage: sim-loop.sh bayes|gray-world" >&2; exit 2 ;;
esac
