# Unit tests of the lead's shared pieces: status strings, pixel layouts, LMS, head, commands.
foreach t : ['common', 'lms', 'head', 'ptcmd', 'rowfile']
  test('core/' + t, executable('core_' + t, t + '.c',
      dependencies : unit_deps, include_directories : unit_inc),
    env : test_env, suite : 'core', timeout : 60)
endforeach
