# End-to-end tests: the pipelines users run, judged by colorservo-report against the
# simulator's ground truth (or, for the real video, by what the CSV holds).
if gst_dep.found()
  e2e_env = test_env
  e2e_env.set('BUILD', meson.project_build_root())
  sim_loop = find_program('sim-loop.sh')
  # The closed loop on the simulated camera through a lights-off event that leaves
  # 30 % of the ambient: ours keeps the ball (or reacquires it within 15 frames).
  test('e2e/sim-loop', sim_loop, args : ['bayes'], env : e2e_env, suite : 'e2e',
       timeout : 600, is_parallel : false, depends : [gstcolorservo, learn_tool])
  # The same scenario (same lighting, off-ambient, noise, seed) with the gray-world +
  # fixed HSV threshold baseline, which must lose the target in >= 60 % of the frames
  # after the lights go off (the paper's Fig. 17 comparison).
  test('e2e/gray-world-baseline', sim_loop, args : ['gray-world'], env : e2e_env,
       suite : 'e2e', timeout : 600, is_parallel : false,
       depends : [gstcolorservo, learn_tool])
  # A running pipeline killed (SIGTERM, SIGKILL): the CSVs parse, the mp4 decodes.
  test('e2e/kill-mid-run', find_program('kill-mid-run.sh'), env : e2e_env, suite : 'e2e',
       timeout : 120, is_parallel : false, depends : [gstcolorservo])
  test('e2e/offline-file', find_program('offline-file.sh'), env : e2e_env, suite : 'e2e',
       timeout : 600, is_parallel : false, depends : [gstcolorservo, learn_tool])
  # A red ball across a lab (python3-mecavideo's VP9 AVI), never tuned on.
  test('e2e/offline-red', find_program('offline-red.sh'), env : e2e_env, suite : 'e2e',
       timeout : 300, depends : [gstcolorservo, learn_tool])
  # The RoboCup stills as a stream through colorclassify ! targetservo mode=static,
  # learned at one venue, scored at its other robot and two other venues (skipped
  # without $CS_SHARED_DATA/robocup_ml).
  test('e2e/robocup-elements', find_program('/usr/bin/python3', 'python3'),
       args : [files('robocup-elements.py')], env : e2e_env, suite : 'e2e', timeout : 300,
       depends : [gstcolorservo, learn_tool])
  test('e2e/learn-progress', find_program('learn-progress.sh'), env : e2e_env,
       suite : 'e2e', timeout : 120, depends : [learn_tool])
  test('e2e/report-static', find_program('/usr/bin/python3', 'python3'),
       args : [files('report-static.py')], env : e2e_env, suite : 'e2e', timeout : 60)
  test('e2e/offline-file-errors', find_program('offline-file-errors.sh'), env : e2e_env,
       suite : 'e2e', timeout : 120, depends : [gstcolorservo, learn_tool])
endif
