# bench/window: windowed (LMS search window, eq. 46–49) vs full-frame classification
# of a ~100 px target in 1920×1080. Prints ms/frame for both and the ratio.
# Uses the synthetic renderer of tests/common (synth_dep), so it needs the tests.
if is_variable('synth_dep')
  bench_window = executable('bench_window', 'bench_window.c',
    dependencies : [libcolorservo_dep, synth_dep, m_dep])
  benchmark('window', bench_window, suite : 'window', timeout : 300)
endif
