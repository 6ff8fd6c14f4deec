project('colorservo', ['c', 'cpp'],
  version : '0.1.0',
  license : 'LGPL-2.1-or-later',
  meson_version : '>= 0.63',
  default_options : ['c_std=gnu11', 'cpp_std=c++17', 'warning_level=2',
                     'buildtype=debugoptimized', 'b_ndebug=if-release'])

cs_version = meson.project_version()
cs_api_version = '0.1'
fs = import('fs')
pkg = import('pkgconfig')

cc = meson.get_compiler('c')
cxx = meson.get_compiler('cpp')

warning_flags = ['-Wmissing-prototypes', '-Wshadow', '-Wpointer-arith',
                 '-Wformat=2', '-Wno-unused-parameter', '-Wno-missing-field-initializers',
                 '-Werror=implicit-function-declaration']
add_project_arguments(cc.get_supported_arguments(warning_flags), language : 'c')
add_project_arguments(cxx.get_supported_arguments(['-Wshadow', '-Wno-unused-parameter',
                      '-Wno-missing-field-initializers']), language : 'cpp')

m_dep = cc.find_library('m', required : false)
thread_dep = dependency('threads')
opencv_dep = dependency('opencv4', version : '>= 4.5')
eigen_dep = dependency('eigen3', version : '>= 3.3')
serialport_dep = dependency('libserialport', required : get_option('serial'))

gst_req = '>= 1.20'
gst_dep = dependency('gstreamer-1.0', version : gst_req, required : get_option('plugin'))
gstbase_dep = dependency('gstreamer-base-1.0', version : gst_req, required : get_option('plugin'))
gstvideo_dep = dependency('gstreamer-video-1.0', version : gst_req, required : get_option('plugin'))
gstcheck_dep = dependency('gstreamer-check-1.0', version : gst_req, required : false)
check_dep = dependency('check', version : '>= 0.10', required : get_option('tests'))

cdata = configuration_data()
cdata.set_quoted('PACKAGE', 'colorservo')
cdata.set_quoted('VERSION', cs_version)
cdata.set_quoted('PACKAGE_VERSION', cs_version)
cdata.set_quoted('GST_PACKAGE_NAME', 'colorservo')
cdata.set_quoted('GST_PACKAGE_ORIGIN', get_option('package-origin'))
cdata.set_quoted('GST_LICENSE', 'LGPL')
cdata.set10('HAVE_LIBSERIALPORT', serialport_dep.found())
# The installed reference (docs/): element messages, metas, control pad, model format.
cs_docdir = get_option('datadir') / 'doc' / 'colorservo'
cdata.set_quoted('CS_DOCDIR', get_option('prefix') / cs_docdir)
configure_file(output : 'config.h', configuration : cdata)
config_inc = include_directories('.')

subdir('lib')
if gst_dep.found() and gstbase_dep.found() and gstvideo_dep.found()
  subdir('plugins')
  subdir('examples')
endif
subdir('tools')
subdir('docs')
if check_dep.found()
  subdir('tests')
endif
subdir('bench')

summary({
  'OpenCV' : opencv_dep.version(),
  'Eigen' : eigen_dep.version(),
  'libserialport' : serialport_dep.found(),
  'GStreamer plugin' : gst_dep.found(),
  'Check tests' : check_dep.found(),
  'gst-check tests' : gstcheck_dep.found(),
}, section : 'Dependencies')
