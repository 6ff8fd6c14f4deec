# Unit tests of lib/control: camera, identification, Kalman, pole placement + PI,
# the two-phase servo on the simulated plant, localisation, the loop-delay estimate.
control_c_args = []
if fs.exists(meson.project_source_root() / 'lib' / 'blob' / 'blob.cpp')
  control_c_args += ['-DCS_HAVE_BLOB=1']   # distance test measures the radius with blob.h
endif
foreach t : ['camera', 'ident', 'kalman', 'placement', 'servo', 'locate', 'delay', 'pose']
  test('control/' + t, executable('control_' + t, t + '.c',
      c_args : control_c_args,
      dependencies : unit_deps, include_directories : unit_inc),
    env : test_env, suite : 'control', timeout : 120)
endforeach
# the closed loop over the head-model family (bench/loop's simulation)
test('control/loop', executable('control_loop', 'loop.c',
    files('../../bench/loop/loopsim.c'),
    dependencies : unit_deps,
    include_directories : [unit_inc, include_directories('../../bench/loop')]),
  env : test_env, suite : 'control', timeout : 120)
