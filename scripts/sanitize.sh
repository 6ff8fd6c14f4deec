#!/bin/sh
# Build with AddressSanitizer + UndefinedBehaviorSanitizer (+ LeakSanitizer) and run the
# whole suite: unit, element, end-to-end and fuzz smoke tests.
#   scripts/sanitize.sh [meson test args]        (BUILD=build-asan by default)
# Clean means: every test passes; any ASan/UBSan/LSan report aborts its process, so a
# report is a failed test (halt_on_error / abort_on_error below).
#
# - The plugin is loaded in-process (GST_REGISTRY_FORK=no): the plugin scanner is not
#   instrumented and could not load an ASan-built plugin.
# - The end-to-end tests run the system's gst-launch-1.0, which is not instrumented
#   either: a wrapper first in PATH ($B/sanitize-bin/gst-launch-1.0) preloads the ASan
#   runtime into it, so our plugin's code in those pipelines runs checked too (leaks
#   of the whole gst-launch process included). Their own registry: $B/registry-e2e.bin.
# - -O1 with debug info: at -O0 Eigen's SVD/EM in model/learn runs
#   ~60x slower under ASan; -O1 keeps the reports' stacks exact enough.
set -eu
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
B=${BUILD:-build-asan}
[ -d "$B" ] || meson setup "$B" -Db_sanitize=address,undefined -Db_lundef=false \
  -Ddebug=true -Doptimization=1 -Db_ndebug=false -Dfuzz-seconds=2
ninja -C "$B"
Babs=$(cd "$B" && pwd)

asan_rt=$(${CC:-cc} -print-file-name=libasan.so)
wrap="$Babs/sanitize-bin"
mkdir -p "$wrap"
cat > "$wrap/gst-launch-1.0" <<EOF
#!/bin/sh
# Written by scripts/sanitize.sh: the system's gst-launch-1.0 with the ASan runtime
# preloaded, so that it can load the ASan-built plugin.
export GST_REGISTRY=\${GST_REGISTRY:-$Babs/registry-e2e.bin}
LD_PRELOAD="$asan_rt\${LD_PRELOAD:+ \$LD_PRELOAD}" exec /usr/bin/gst-launch-1.0 "\$@"
EOF
chmod +x "$wrap/gst-launch-1.0"
export PATH="$wrap:$PATH"

export GST_REGISTRY_FORK=no
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$(pwd)/tests/lsan.supp}
meson test -C "$B" --print-errorlogs --num-processes 2 --timeout-multiplier 3 "$@"
