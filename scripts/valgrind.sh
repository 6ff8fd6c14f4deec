#!/bin/sh
# Run the whole suite under valgrind memcheck (see tests/meson.build 'valgrind' setup).
#   scripts/valgrind.sh [meson test args]
set -eu
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
B=${BUILD:-build}
[ -d "$B" ] || meson setup "$B"
ninja -C "$B"
meson test -C "$B" --setup valgrind --no-suite fuzz --print-errorlogs --num-processes 2 "$@"
