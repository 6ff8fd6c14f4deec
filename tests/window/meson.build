# tests/window: the LMS search-window predictor (paper section 3.5, eq. 46–49).
test('window/predictor', executable('test_window', 'test_window.c',
    dependencies : unit_deps, include_directories : unit_inc),
  env : test_env, suite : 'window', timeout : 120)
