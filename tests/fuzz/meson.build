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
}
if clang.found()
  foreach name, srcs : fuzz_targets
    test('fuzz/' + name, find_program('run-fuzz.sh'),
      args : [meson.project_source_root(), meson.project_build_root(), name,
              fuzz_seconds.to_string()] + srcs,
      env : test_env, suite : 'fuzz', timeout : fuzz_seconds + 240)
  endforeach
endif
