#!/bin/sh
# Build one libFuzzer target with clang (+ASan/UBSan) and run it.
#   run-fuzz.sh SRCROOT BUILDDIR TARGET SECONDS [extra sources relative to SRCROOT...]
# A short run (a few seconds) is part of the test suite; a long run is
#   tests/fuzz/run-fuzz.sh . build TARGET 3600 ...   (see README "Robustness").
# Prints the number of executions; exits non-zero on any crash, leak or UB report.
set -eu
src=$1; build=$2; target=$3; secs=$4; shift 4
CLANG=${CLANG:-clang}
CLANGXX=${CLANGXX:-clang++}
out="$build/fuzz"
mkdir -p "$out/$target-corpus"
objs=""
for f in "$@"; do
  case "$f" in
    *.cpp) comp="$CLANGXX -std=c++17 $(pkg-config --cflags eigen3 opencv4)" ;;
    *) comp="$CLANG -std=gnu11" ;;
  esac
  o="$out/$target-$(echo "$f" | tr '/.' '__').o"
  $comp -g -O1 -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined \
    -I"$src/lib" -I"$build" -c "$src/$f" -o "$o"
  objs="$objs $o"
done
$CLANG -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I"$src/lib" -c "$src/tests/fuzz/fuzz_$target.c" -o "$out/fuzz_$target.o"
link=$CLANG
case "$*" in *.cpp*) link="$CLANGXX" ;; esac
# shellcheck disable=SC2086
$link -fsanitize=fuzzer,address,undefined "$out/fuzz_$target.o" $objs \
  $(case "$*" in *.cpp*) pkg-config --libs opencv4 ;; esac) -lm -o "$out/fuzz_$target"
log="$out/$target.log"
if ! "$out/fuzz_$target" -max_total_time="$secs" -print_final_stats=1 -timeout=10 \
      -rss_limit_mb=2048 "$out/$target-corpus" "$src/tests/fuzz/corpus/$target" >"$log" 2>&1; then
  tail -60 "$log"
  echo "fuzz $target: FAILED (log: $log)"
  exit 1
fi
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
echo "fuzz $target: ${execs:-?} executions in ${secs}s, no crash, leak or UB"
