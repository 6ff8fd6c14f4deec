# Pan-tilt protocols: codecs against documented byte vectors, the head-side server,
# and the transports (serial errors; full path over TCP/UDP on 127.0.0.1).
ptz_test_args = ['-DHAVE_SERIAL=' + (serialport_dep.found() ? '1' : '0')]
foreach t : ['codec', 'server', 'link', 'tools', 'guard']
  test('ptz/' + t, executable('test_ptz_' + t, 'test_' + t + '.c',
      c_args : ptz_test_args,
      dependencies : unit_deps + [thread_dep],
      include_directories : unit_inc),
    env : test_env, suite : 'ptz', timeout : 120)
endforeach
