# Tests. Unit tests (Check) live in one folder per library area, element tests
# (gst-check / GstHarness) in elements/, end-to-end pipeline tests in e2e/, fuzz
# targets in fuzz/. Every test gets the environment below.
shared_data_dir = meson.project_source_root() / '..' / 'shared' / 'data'

test_env = environment()
test_env.set('CK_DEFAULT_TIMEOUT', '300')
test_env.set('CS_SHARED_DATA', shared_data_dir)
test_env.set('CS_SOURCE_ROOT', meson.project_source_root())
test_env.set('CS_BUILD_ROOT', meson.project_build_root())
if gst_dep.found()
  # Isolated registry: our plugin from the build tree plus the system's plugins
  # (videotestsrc, appsrc, encoders) — never a colorservo installed on the machine.
  test_env.set('GST_PLUGIN_PATH_1_0', meson.project_build_root() / 'plugins')
  test_env.set('GST_PLUGIN_SYSTEM_PATH_1_0', gst_dep.get_variable('pluginsdir'))
  test_env.set('GST_PLUGIN_LOADING_WHITELIST', '')
  test_env.set('GST_DEBUG', 'GST_REFCOUNTING:2,*:1')
endif

# Unit-test helper: cs_test(name, sources [, deps, timeout, suite])
unit_deps = [libcolorservo_dep, check_dep, m_dep]
unit_inc = include_directories('.')

# tests/common: helpers shared by tests (synthetic images); defines synth_dep.
if fs.exists('common' / 'meson.build')
  subdir('common')
endif

foreach area : ['core', 'colour', 'model', 'blob', 'control', 'window', 'ptz', 'sim', 'tools']
  if fs.exists(area / 'meson.build')
    subdir(area)
  endif
endforeach
if gst_dep.found() and gstcheck_dep.found()
  subdir('elements')
endif
foreach extra : ['e2e', 'fuzz', 'interop', 'examples', 'install']
  if fs.exists(extra / 'meson.build')
    subdir(extra)
  endif
endforeach

# Memory checking: `meson test -C build --setup valgrind` runs every test under
# memcheck (Check's fork off, GLib's slice allocator off, our suppressions for the
# one-time allocations of GLib's type system, GStreamer's registry and OpenCV).
# GLib's own suppressions are used when installed (Debian: libglib2.0-dev); Debian does
# not install GStreamer's (gstreamer.supp stays in its source tree), so valgrind.supp
# covers GStreamer's process-lifetime allocations itself.
# Whole suite: scripts/valgrind.sh (fuzz and e2e excluded, see there).
valgrind = find_program('valgrind', required : false)
valgrind_supps = ['--suppressions=' + meson.current_source_dir() / 'valgrind.supp']
glib_supp = '/usr/share/glib-2.0/valgrind/glib.supp'
if fs.exists(glib_supp)
  valgrind_supps += ['--suppressions=' + glib_supp]
endif
if valgrind.found()
  add_test_setup('valgrind',
    exe_wrapper : [valgrind, '--tool=memcheck', '--error-exitcode=1', '--leak-check=full',
                   '--show-leak-kinds=definite', '--errors-for-leak-kinds=definite',
                   '--num-callers=30', '--trace-children=no'] + valgrind_supps,
    env : {'CK_FORK' : 'no', 'G_SLICE' : 'always-malloc', 'G_DEBUG' : 'gc-friendly',
           'GST_REGISTRY_FORK' : 'no', 'CS_UNDER_VALGRIND' : '1'},
    timeout_multiplier : 20)
endif
# Sanitizers use their own build: see scripts/sanitize.sh (ASan + UBSan).
