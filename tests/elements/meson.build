# GstHarness tests, one file per element: tests/elements/<element>.c
element_test_deps = [gst_dep, gstbase_dep, gstvideo_dep, gstcheck_dep, libcolorservo_dep, m_dep]
foreach e : plugin_elements + ['generic', 'badinput', 'stress', 'metas', 'pantiltsink_faults',
    'outputs']
  if fs.exists(e + '.c')
    exe = executable('elements_' + e, e + '.c', files('../../plugins/gstcsmeta.c'),
      c_args : ['-DGST_USE_UNSTABLE_API'],
      include_directories : [config_inc, plugin_inc, unit_inc],
      dependencies : element_test_deps)
    env = test_env
    env.set('GST_REGISTRY', meson.current_build_dir() / 'registry-' + e + '.bin')
    test('elements/' + e, exe, env : env, timeout : 300, suite : 'elements',
         depends : gstcolorservo)
  endif
endforeach
