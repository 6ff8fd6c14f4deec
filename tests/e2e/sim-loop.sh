#!/bin/sh
# End-to-end: the paper's Fig. 17 comparison in one scenario. The simulated closed loop
# (pipelines/sim-closed-loop.sh) at 320x240 for 10 s, the ball passing by while the
# lights go off at 5 s and only 30 % of the ambient stays on the ball (OFF_AMBIENT=0.3:
# the lamp's inter-reflected share goes with it; the ball is ~8x dimmer, its G and B
# channels fall to ~15 counts, where the simulator's noise is ~10 counts), in a room
# whose window keeps a daylight patch lit; default sensor noise (NOISE=1), seed 1.
# Both methods run exactly this scenario (same lighting, OFF_AMBIENT, noise, seed):
#   sim-loop.sh bayes       our classifier (colorclassify method=bayes, with the
#                           sensor noise propagated into its likelihoods, noise-sigma
#                           2.4): must keep the target centred (RMS <= 12 px), never
#                           lose it for more than N = 15 frames in a row (keeps it or
#                           reacquires it within 0.5 s), engage the adaptive phase and
#                           estimate the distance within 10 %.
#   sim-loop.sh gray-world  gray-world + fixed threshold (colorclassify
#                           method=gray-world): must lose the ball in at least
#                           M = 60 % of the frames from 5.5 s on (its HSV V range,
#                           tuned in the lamp's light, no longer holds).
# Measured (seeds 1, 2, 3): bayes 0 frames lost, RMS 1.9-2.0 px, distance 2.3-2.6 %; gray-world 100 % lost
# after 5.5 s. With the noise colorservo-learn measures stored in the model (format 4,
# 2026-12-25; sigma 2.55, exponent 0.42 on these frames), seed 1, two runs: RMS 0.9 /
# 0.8 px, distance 2.7 / 2.7 % (before: 0.8 / 1.0 px, 2.3 / 2.4 %). Before the noise propagation ours lost 100 % too (and still does with
# noise-sigma=0, i.e. NOISE_SIGMA=0).
set -eu
method=$1
src=${CS_SOURCE_ROOT:?}
out=${CS_BUILD_ROOT:?}/e2e-$method
rm -rf "$out"
mkdir -p "$out"
export FRAMES=300 WIDTH=320 HEIGHT=240 EVENT_TIME=5 LIVE=true CLASSIFIER=$method
export OFF_AMBIENT=0.3 NOISE=1 SEED=1
export MODEL="$out/model.csm"
case $method in
  bayes)
    export REPORT_ARGS="--check --max-rms 12 --max-lost-run 15 --max-dist-err 0.10 \
      --lost-after 5.5 \
      --require-adaptive"
    exec "$src/pipelines/sim-closed-loop.sh" "$out" ;;
  gray-world)
    export REPORT_ARGS="--lost-after 5.5 --check-lost-after 0.6"
    exec "$src/pipelines/sim-closed-loop.sh" "$out" ;;
  *) echo "usage: sim-loop.sh bayes|gray-world" >&2; exit 2 ;;
esac
