# tests/colour: l1l2l3 and baselines (colour.h), the per-pixel classifier (classify.h),
# and the real-light evaluation on the RoboCup data (skipped without it).
colour_test_deps = unit_deps + [synth_dep]
colour_helpers = files('testmodel.c')

test('colour/l1l2l3', executable('test-colour-l1l2l3', 'test-l1l2l3.c', colour_helpers,
    dependencies : colour_test_deps, include_directories : unit_inc),
  env : test_env, suite : 'colour', timeout : 120)

test('colour/classify', executable('test-colour-classify', 'test-classify.c',
    colour_helpers, dependencies : colour_test_deps, include_directories : unit_inc),
  env : test_env, suite : 'colour', timeout : 120)
