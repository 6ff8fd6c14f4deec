#!/bin/sh
# Build with AddressSanitizer + UndefinedBehaviorSanitizer and run the whole suite.
#   scripts/sanitize.sh [meson test args]
# The plugin is loaded in-process (GST_REGISTRY_FORK=no): the plugin scanner is not
# instrumented and could not load an ASan-built plugin.
set -eu
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
B=${BUILD:-build-asan}
[ -d "$B" ] || meson setup "$B" -Db_sanitize=address,undefined -Db_lundef=false \
  -Dbuildtype=debug -Dfuzz-seconds=2
ninja -C "$B"
export GST_REGISTRY_FORK=no
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$(pwd)/tests/lsan.supp}
meson test -C "$B" --print-errorlogs --num-processes 2 "$@"
