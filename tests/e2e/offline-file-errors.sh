#!/bin/sh
# pipelines/offline-file.sh on bad input: every error is a message and a non-zero
# exit, and leaves nothing of the run behind (no empty outputs, no model learned from
# the simulator behind the user's back, no model written to a mistyped MODEL path).
set -u
src=${CS_SOURCE_ROOT:?}
out=${CS_BUILD_ROOT:?}/e2e-offline-errors
rm -rf "$out"; mkdir -p "$out"
script="$src/pipelines/offline-file.sh"
fail=0
expect () {  # expect WHAT WANT_RC DIR, then the command
  what=$1 want=$2 dir=$3; shift 3
  "$@" > "$out/log" 2>&1; rc=$?
  left=$(ls -A "$dir" 2>/dev/null | wc -l)
  if [ "$rc" != "$want" ] || [ "$left" != 0 ] || ! grep -q "offline-file.sh:" "$out/log"; then
    echo "FAIL: $what: exit $rc (want $want), $left files left in $dir"; cat "$out/log"; fail=1
  else
    echo "ok: $what: exit $rc, $(grep 'offline-file.sh:' "$out/log" | head -1)"
  fi
}
printf 'not a video\n' > "$out/bad.mp4"
expect "missing video" 2 "$out/r1" env MODEL="$out/none.csm" "$script" "$out/missing.mp4" "$out/r1"
expect "no model source" 2 "$out/r2" env -u MODEL "$script" "$out/bad.mp4" "$out/r2"
expect "mistyped MODEL" 2 "$out/r3" env MODEL="$out/modle.csm" "$script" "$out/bad.mp4" "$out/r3"
test -e "$out/modle.csm" && { echo "FAIL: a model was written to the mistyped path"; fail=1; }
expect "two model sources" 2 "$out/r4" env MODEL="$out/bad.mp4" LEARN_REGION=1,1,8,8 \
  "$script" "$out/bad.mp4" "$out/r4"
# a model file that is no model: the pipeline fails, and OUT holds nothing of the run
mkdir -p "$out/r5"
env MODEL="$out/bad.mp4" "$script" "$src/tests/e2e/balle-jbart-track.txt" "$out/r5" > "$out/log" 2>&1; rc=$?
left=$(ls -A "$out/r5" | wc -l)
if [ "$rc" = 0 ] || [ "$left" != 0 ]; then
  echo "FAIL: failing pipeline: exit $rc, left: $(ls -A "$out/r5")"; fail=1
else
  echo "ok: failing pipeline: exit $rc, nothing left"
fi
exit $fail
