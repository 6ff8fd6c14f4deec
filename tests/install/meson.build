# `meson install --destdir` and what it must install (check-install.py).
sys_python_i = find_program('/usr/bin/python3', 'python3', required : false)
if sys_python_i.found() and is_variable('example_track')
  install_deps = [gstcolorservo, example_track]
  foreach name, exe : tool_exes
    install_deps += exe
  endforeach
  test('install/destdir', sys_python_i,
       args : [files('check-install.py'), meson.project_build_root(),
               meson.project_source_root(), get_option('prefix'), get_option('datadir'),
               get_option('bindir'), get_option('libdir')],
       env : test_env, suite : 'install', timeout : 120, is_parallel : false,
       depends : install_deps)
endif
