#!/bin/sh
# Run the suite under valgrind memcheck (the 'valgrind' test setup in tests/meson.build:
# GStreamer's and our suppressions, Check's fork off, GLib's slice allocator off).
#   scripts/valgrind.sh [meson test args]          (BUILD=build by default)
# Clean means: every test passes; memcheck exits 1 (a failed test) on any invalid
# read/write, use of uninitialised memory or definitely lost block.
# Excluded: the fuzz suite (libFuzzer targets are already ASan-built; the telemetry
# fuzzer is Python) and the e2e suite (shell scripts driving gst-launch-1.0 in real
# time: under memcheck's ~30x slowdown the closed loop misses its deadlines, and the
# same elements are covered in-process by the element tests), and the interop and
# examples suites (a shell script or /usr/bin/python3 runs there, and our code in
# their child processes is not traced, so memcheck would check the interpreter, not
# us; their timing bounds do not hold under it). scripts/sanitize.sh runs those under
# ASan instead (the python-gi suite aside).
set -eu
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
B=${BUILD:-build}
[ -d "$B" ] || meson setup "$B"
ninja -C "$B"
meson test -C "$B" --setup valgrind --no-suite fuzz --no-suite e2e --no-suite interop \
  --no-suite examples --print-errorlogs \
  --num-processes 2 "$@"
