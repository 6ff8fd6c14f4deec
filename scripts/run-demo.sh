#!/bin/sh
# The main job: install what is needed, build, and run the whole system on the
# simulated pan-tilt camera (learn the ball's colour model from the simulator, then
# track the ball through a lights-off event with the head driven over Pelco-D/TCP).
# Results (annotated video, telemetry CSV, plots, summary) go to out/demo/.
#   scripts/run-demo.sh [OUT_DIR]      (pipeline settings: see pipelines/sim-closed-loop.sh)
set -eu
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
[ -d build ] || meson setup build
ninja -C build
BUILD=build exec ./pipelines/sim-closed-loop.sh "${1:-out/demo}"
