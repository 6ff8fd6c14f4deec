# bench/element: colorclassify's per-frame cost as an element against OpenCV
# cvtColor(RGB2HSV) + inRange on the same 1080p frames in the same thread (ball and
# cluttered scenes), display=overlay's extra cost, the search window's ratio, streams
# per core (N pipelines 640x480@30 in one process) and frame-in → command-bytes-out
# latency, each checked against its goal (issue 14: a "SHORT OF GOAL" line and exit
# status 3 when one is missed). Needs the plugin, GStreamer app, OpenCV and the
# synthetic renderer.
if gst_dep.found() and gstbase_dep.found() and is_variable('gstcolorservo')
  gstapp_dep_el = dependency('gstreamer-app-1.0', version : gst_req, required : false)
  if gstapp_dep_el.found()
    bench_element = executable('bench_element', 'bench-element.cpp',
      files('../../tests/common/synth.c'),
      include_directories : include_directories('../../tests/common'),
      dependencies : [libcolorservo_dep, opencv_dep, gst_dep, gstapp_dep_el, thread_dep,
        m_dep])
    bench_element_env = environment()
    bench_element_env.set('GST_PLUGIN_PATH_1_0', plugins_build_dir)
    bench_element_env.set('GST_REGISTRY', meson.current_build_dir() / 'registry.bin')
    benchmark('element', bench_element, env : bench_element_env, suite : 'element',
      timeout : 600, depends : gstcolorservo)
  endif
endif
