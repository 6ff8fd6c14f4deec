# tests/sim: embedded spectra and the scene renderer of the simulated pan-tilt camera
# (geometry vs ground truth, lighting schedules, sensor noise, errors, speed).
test('sim/scene', executable('test_sim_scene', 'test_scene.c',
    dependencies : unit_deps, include_directories : unit_inc),
  env : test_env, suite : 'sim', timeout : 120)
