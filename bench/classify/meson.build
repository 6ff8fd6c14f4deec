# bench/classify: full-frame 1920x1080 classification (10 lighting conditions) against
# OpenCV cvtColor(RGB2HSV) + inRange, one core. Prints ms/frame and the ratio; then
# the RoboCup stills of ../shared/data when there (a model learned on De Locht).
bench_classify = executable('bench-classify', 'bench-classify.cpp',
  files('../../tests/common/synth.c'),
  include_directories : include_directories('../../tests/common'),
  dependencies : [libcolorservo_dep, opencv_dep, m_dep])
bench_classify_env = environment()
bench_classify_env.set('CS_SHARED_DATA', meson.project_source_root() / '..' / 'shared' / 'data')
benchmark('classify', bench_classify, args : ['30'], timeout : 300, env : bench_classify_env)
