# tests/blob: the blob stage (morphology, components, ellipse/circle fits, patch).
test('blob/blob', executable('test_blob', 'test_blob.c',
    dependencies : unit_deps, include_directories : unit_inc),
  env : test_env, suite : 'blob', timeout : 120)
