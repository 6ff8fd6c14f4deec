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

# Real light: learn on De Locht, detect in Bangkok and Bordeaux against HSV
# (exits 77 — skipped — without $CS_SHARED_DATA/robocup_ml).
test('colour/robocup', executable('test-colour-robocup', 'robocup.c', 'imgload.cpp',
    dependencies : unit_deps + [opencv_dep], include_directories : unit_inc),
  env : test_env, suite : 'colour', timeout : 300, should_fail : false)

# The optimised classifier (tables, AVX2 phases 1 and 2, prefetch) against a plain
# scalar evaluation of eq. 10–12, and its AVX2 path against its scalar path.
test('colour/classify-ref', executable('test-colour-classify-ref', 'test-classify-ref.c',
    colour_helpers, dependencies : colour_test_deps, include_directories : unit_inc),
  env : test_env, suite : 'colour', timeout : 60)

# The sensor-noise estimate (noise.h) on synth scenes with known noise, its refusals
# and its cost on a 640×480 frame.
test('colour/noise', executable('test-colour-noise', 'test-noise.c',
    dependencies : colour_test_deps, include_directories : unit_inc),
  env : test_env, suite : 'colour', timeout : 120)

# The rendered stress family (issue 12): a red ball before a Mondrian of near-hue
# reflectances, learned under D65, under every other embedded lamp, 12000 K, ×0.2,
# lights-off and another camera response; this file's own renderer.
test('colour/stress', executable('test-colour-stress', 'stress.c',
    dependencies : colour_test_deps, include_directories : unit_inc),
  env : test_env, suite : 'colour', timeout : 300)
