# The GStreamer plugin "colorservo": one gst<element>.c/.h per element.
plugin_elements = ['colorclassify', 'windowcrop', 'targetservo', 'pantiltsink', 'pantiltsimsrc']

plugin_sources = files('plugin.c', 'gstcsmeta.c', 'gstcsmemory.c', 'gstcstext.c')
plugin_have = []
foreach e : plugin_elements
  if fs.exists('gst' + e + '.c')
    plugin_sources += files('gst' + e + '.c')
    plugin_have += e
  endif
endforeach

# plugin-elements.h: the X-macro list plugin.c registers, with the headers.
elements_h = ''
foreach e : plugin_have
  elements_h += '#include "gst' + e + '.h"\n'
endforeach
elements_h += '#define CS_PLUGIN_ELEMENTS(X) \\\n'
foreach e : plugin_have
  elements_h += '  X (' + e + ') \\\n'
endforeach
elements_h += '\n'
plugin_elements_h = configure_file(output : 'plugin-elements.h',
  configuration : configuration_data({'ELEMENTS' : elements_h}),
  input : 'plugin-elements.h.in')

plugins_install_dir = get_option('libdir') / 'gstreamer-1.0'
gstcolorservo = library('gstcolorservo', plugin_sources,
  c_args : ['-DHAVE_CONFIG_H', '-DGST_USE_UNSTABLE_API'],
  include_directories : [config_inc, include_directories('.')],
  dependencies : [libcolorservo_dep, gst_dep, gstbase_dep, gstvideo_dep, m_dep]
      + (serialport_dep.found() ? [serialport_dep] : []),
  install : true,
  install_dir : plugins_install_dir)

plugins_build_dir = meson.current_build_dir()
plugin_inc = include_directories('.')
