# tests/model: learning (SVD + EM, Fig. 1), model file, online update (eq. 13).
foreach t : ['learn', 'file', 'update']
  if fs.exists(t + '.c')
    test('model/' + t, executable('test_model_' + t, t + '.c',
        dependencies : unit_deps + [synth_dep],
        include_directories : unit_inc),
      env : test_env, suite : 'model', timeout : 120)
  endif
endforeach

# tools/colorservo-learn end to end: a generated PNG sequence (and YOLO labels) in,
# a model file out that loads; bad input fails with a clear message.
# (tools/meson.build does not export the tool target, so it is found by path; it is
# built by default.)
python3 = find_program('python3', required : false)
if python3.found() and (fs.exists('../../tools/colorservo-learn.cpp') or fs.exists('../../tools/colorservo-learn.c'))
  test('model/learn-tool', python3,
    args : [files('learn_tool.py'), meson.project_build_root() / 'tools' / 'colorservo-learn'],
    env : test_env, suite : 'model', timeout : 120)
endif
if python3.found() and (fs.exists('../../tools/colorservo-learn.cpp') or fs.exists('../../tools/colorservo-learn.c'))
  test('model/learn-robocup', python3,
    args : [files('learn_robocup.py'), meson.project_build_root() / 'tools' / 'colorservo-learn'],
    env : test_env, suite : 'model', timeout : 120, should_fail : false)
endif

# The YOLO label parser of colorservo-learn --labels (tools/labels.c, tool-private).
test('model/labels', executable('test_model_labels', 'labels.c',
    meson.project_source_root() / 'tools' / 'labels.c',
    dependencies : unit_deps, include_directories : unit_inc),
  env : test_env, suite : 'model', timeout : 120)

# colorservo-learn's warning when the noise calibration's choice is chance
# (tools/validate.cpp cs_calibration_warning, tool-private).
test('model/calibration-warning', executable('test_model_calwarn', 'calwarn.cpp',
    meson.project_source_root() / 'tools' / 'validate.cpp',
    meson.project_source_root() / 'tools' / 'labels.c',
    dependencies : [libcolorservo_dep, opencv_dep], include_directories : unit_inc),
  env : test_env, suite : 'model', timeout : 60)
