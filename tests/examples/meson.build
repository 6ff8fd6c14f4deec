# The embedding examples run as users run them, and the ROI lookup from Python/GI
# (check-examples.py; skips when python3-gi or the GStreamer typelibs are missing).
# Suite python-gi: the tests whose Python process loads the plugin itself (left out of
# scripts/sanitize.sh: CPython cannot load an ASan-built plugin).
sys_python = find_program('/usr/bin/python3', 'python3', required : false)
if sys_python.found() and is_variable('example_track')
  check_examples = files('check-examples.py')
  test('examples/track-py', sys_python,
       args : [check_examples, 'py', meson.project_source_root() / 'examples' / 'track.py'],
       env : test_env, suite : ['examples', 'python-gi'], timeout : 120,
       depends : [gstcolorservo])
  test('examples/track-c', sys_python,
       args : [check_examples, 'c', example_track.full_path()],
       env : test_env, suite : 'examples', timeout : 120,
       depends : [gstcolorservo, example_track])
  test('examples/gi-roi-lookup', sys_python, args : [check_examples, 'gi'],
       env : test_env, suite : ['examples', 'python-gi'], timeout : 120,
       depends : [gstcolorservo])
endif
