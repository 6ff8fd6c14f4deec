# tests/model: learning (SVD + EM, Fig. 1), model file, online update (eq. 13).
foreach t : ['learn', 'file', 'update']
  if fs.exists(t + '.c')
    test('model/' + t, executable('test_model_' + t, t + '.c',
        dependencies : unit_deps + [synth_dep],
        include_directories : unit_inc),
      env : test_env, suite : 'model', timeout : 120)
  endif
endforeach
