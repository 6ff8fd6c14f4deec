# The Python tools against awkward input.
python3_tools = find_program('python3', required : false)
if python3_tools.found()
  test('tools/report', python3_tools,
    args : [files('report.py'), meson.project_source_root() / 'tools' / 'colorservo-report.py'],
    env : test_env, suite : 'tools', timeout : 120)
endif
if python3_tools.found() and fs.exists('../../tools/colorservo-learn.cpp')
  test('tools/learn-input', python3_tools,
    args : [files('learn_input.py'), meson.project_build_root() / 'tools' / 'colorservo-learn',
            meson.project_source_root()],
    env : test_env, suite : 'tools', timeout : 120)
endif
