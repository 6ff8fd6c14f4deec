# bench/loop: the servo closed around the head-model family at 5–60 fps (library level,
# deterministic): RMS centring error, frames out of view, frames in phase 2 per
# (head, fps) cell, PI alone beside it (`bench_loop --old` adds the former pose policy).
loopsim_src = files('loopsim.c')
loopsim_inc = include_directories('.')
bench_loop = executable('bench_loop', 'bench_loop.c', loopsim_src,
  dependencies : [libcolorservo_dep, m_dep])
benchmark('loop', bench_loop, suite : 'loop', timeout : 300)
