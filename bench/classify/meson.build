# bench/classify: full-frame 1920x1080 classification (10 lighting conditions) against
# OpenCV cvtColor(RGB2HSV) + inRange, one core. Prints ms/frame and the ratio.
bench_classify = executable('bench-classify', 'bench-classify.cpp',
  files('../../tests/common/synth.c'),
  include_directories : include_directories('../../tests/common'),
  dependencies : [libcolorservo_dep, opencv_dep, m_dep])
benchmark('classify', bench_classify, args : ['30'], timeout : 300)
