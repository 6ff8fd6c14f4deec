# bench/ptz: command-buffer-in → bytes-on-the-wire latency of pantiltsink over TCP
# loopback (median, p99), against the library path (encode + cs_link_write) measured
# in the same run. Needs the plugin (GStreamer) and runs it from the build tree.
if gst_dep.found() and gstbase_dep.found() and is_variable('gstcolorservo')
  gstapp_dep = dependency('gstreamer-app-1.0', version : gst_req, required : false)
  if gstapp_dep.found()
    bench_ptz = executable('bench_ptz', 'bench_ptz.c',
      dependencies : [libcolorservo_dep, gst_dep, gstapp_dep, thread_dep, m_dep])
    bench_ptz_env = environment()
    bench_ptz_env.set('GST_PLUGIN_PATH_1_0', plugins_build_dir)
    bench_ptz_env.set('GST_REGISTRY', meson.current_build_dir() / 'registry.bin')
    benchmark('ptz', bench_ptz, env : bench_ptz_env, suite : 'ptz', timeout : 300,
      depends : gstcolorservo)
  endif
endif
