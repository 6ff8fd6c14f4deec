# Fuzz smoke runs: each target is built by clang with libFuzzer + ASan/UBSan and run for
# a few seconds over its seed corpus (tests/fuzz/corpus/<target>/). The sources each
# target needs are listed here (relative to the source root).
clang = find_program('clang', required : false)
fuzz_seconds = get_option('fuzz-seconds')
fuzz_targets = {
  'ptcmd' : ['lib/ptcmd.c', 'lib/common.c'],
  'model' : ['lib/model/modelfile.c', 'lib/model/update.c', 'lib/common.c'],
  'ptz' : ['lib/ptz/codec.c', 'lib/ptz/server.c', 'lib/head.c', 'lib/common.c'],
  'camera' : ['lib/control/camera.cpp', 'lib/common.c'],
  'labels' : ['tools/labels.c'],
  'head' : ['lib/head.c', 'lib/common.c'],
}
if clang.found()
  foreach name, srcs : fuzz_targets
    test('fuzz/' + name, find_program('run-fuzz.sh'),
      args : [meson.project_source_root(), meson.project_build_root(), name,
              fuzz_seconds.to_string()] + srcs,
      env : test_env, suite : 'fuzz', timeout : fuzz_seconds + 240)
  endforeach
endif

# The telemetry / ground-truth CSV input of tools/colorservo-report.py: a deterministic
# mutation fuzzer (fixed seed) over excerpts of real runs (corpus/telemetry/). No C code
# reads these CSVs (targetservo and pantiltsimsrc only write them), so no libFuzzer
# target. Long run: tests/fuzz/fuzz_telemetry.py tools/colorservo-report.py \
#   tests/fuzz/corpus/telemetry --iterations 1000000 --seed N --out crashes
sys_python3 = find_program('/usr/bin/python3', required : false)
if sys_python3.found()
  test('fuzz/telemetry', sys_python3,
    args : [files('fuzz_telemetry.py'), meson.project_source_root() / 'tools' / 'colorservo-report.py',
            meson.current_source_dir() / 'corpus' / 'telemetry',
            '--iterations', '4000', '--out', meson.current_build_dir() / 'telemetry-crashes'],
    env : test_env, suite : 'fuzz', timeout : 240)
endif
