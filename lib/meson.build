# libcolorservo: the algorithms, no GStreamer.
# Each area appends its sources to lib_sources and its public headers (which live in
# colorservo/) to lib_headers from its own meson.build, so areas grow independently.
lib_sources = files('common.c', 'lms.c', 'head.c', 'ptcmd.c', 'rowfile.c')
lib_headers = files('colorservo/common.h', 'colorservo/target.h',
                    'colorservo/lms.h', 'colorservo/head.h',
                    'colorservo/ptcmd.h', 'colorservo/rowfile.h')
lib_deps = [m_dep, thread_dep, opencv_dep, eigen_dep]

subdir('colour')   # RGB -> l1l2l3, colour-constancy baselines, pixel classification
subdir('model')    # learning (SVD + EM), model file, online update
subdir('blob')     # morphology, components, ellipse/circle fit -> cs_target
subdir('control')  # camera, identification, Kalman, pole placement, PI, servo, locate
subdir('window')   # LMS search-window predictor
subdir('ptz')      # pan-tilt protocol codecs and transports
subdir('sim')      # scene renderer and simulated pan-tilt camera

lib_inc = include_directories('.')

libcolorservo = library('colorservo-' + cs_api_version, lib_sources,
  include_directories : [lib_inc, config_inc],
  dependencies : lib_deps + (serialport_dep.found() ? [serialport_dep] : []),
  version : cs_version,
  install : true)

libcolorservo_dep = declare_dependency(link_with : libcolorservo,
  include_directories : lib_inc,
  dependencies : [m_dep, thread_dep])

install_headers(lib_headers, subdir : 'colorservo-' + cs_api_version / 'colorservo')

pkg.generate(libcolorservo,
  name : 'colorservo',
  description : 'Colour-target detection under varying light and pan-tilt visual servoing',
  subdirs : 'colorservo-' + cs_api_version,
  filebase : 'colorservo-' + cs_api_version)
