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
for tool in gst-launch-1.0 gst-inspect-1.0; do
  cat > "$wrap/$tool" <<EOF
#!/bin/sh
# Written by scripts/sanitize.sh: the system's $tool with the ASan runtime
# preloaded, so that it can load the ASan-built plugin.
export GST_REGISTRY=\${GST_REGISTRY:-$Babs/registry-e2e.bin}
LD_PRELOAD="$asan_rt\${LD_PRELOAD:+ \$LD_PRELOAD}" exec /usr/bin/$tool "\$@"
EOF
  chmod +x "$wrap/$tool"
done
export PATH="$wrap:$PATH"

export GST_REGISTRY_FORK=no
# Scan every test registry first, in a process of its own: a scan in-process loads all
# of the system's plugins into the test, and one of them takes over GLib's log handler,
# so gst-check's ASSERT_WARNING saw no warning (elements/badinput, first run only).
/usr/bin/python3 - "$B" "$Babs/registry-e2e.bin" <<'PY'
import json, os, subprocess, sys
tests = json.loads(subprocess.check_output(["meson", "introspect", sys.argv[1], "--tests"]))
envs = {t["env"]["GST_REGISTRY"]: t["env"] for t in tests if "GST_REGISTRY" in t["env"]}
e2e = [t["env"] for t in tests if t["suite"] and "e2e" in t["suite"][0]]
if e2e:
    envs[sys.argv[2]] = dict(e2e[0], GST_REGISTRY=sys.argv[2])
for reg, env in sorted(envs.items()):      # quick when the registry is up to date
    e = dict(os.environ, **env, ASAN_OPTIONS="detect_leaks=0")
    subprocess.run(["gst-inspect-1.0", "colorservo"], env=e, check=True,
                   stdout=subprocess.DEVNULL)
PY
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$(pwd)/tests/lsan.supp}
# Tests that scale their work down under a checker (colour/stress) read this.
export CS_UNDER_SANITIZER=1
# Suite python-gi is left out: its Python processes load the plugin themselves, and
# CPython (not instrumented) can load an ASan-built plugin only with the runtime
# preloaded, which then reports CPython's own exit-time allocations as leaks. Its
# C twin, examples/track-c, runs here.
if [ $# -eq 0 ]; then set -- --no-suite python-gi; fi
meson test -C "$B" --print-errorlogs --num-processes 2 --timeout-multiplier 3 "$@"
