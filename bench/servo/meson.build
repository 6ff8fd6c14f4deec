# bench/servo: element-to-command latency of targetservo — a video buffer with a target
# meta in on the sink pad → its command line out on the control pad (through the pad's
# own thread) — median and p99 over many buffers, against the library-only cost of the
# same per-frame work (two servo axes + localisation + command formatting).
if is_variable('gstcolorservo')
  bench_servo = executable('bench_servo', 'bench_servo.c', files('../../plugins/gstcsmeta.c'),
    c_args : ['-DGST_USE_UNSTABLE_API'],
    include_directories : [config_inc, plugin_inc],
    dependencies : [libcolorservo_dep, gst_dep, gstbase_dep, gstvideo_dep, m_dep])
  bench_env = environment()
  bench_env.set('GST_PLUGIN_PATH_1_0', meson.project_build_root() / 'plugins')
  bench_env.set('GST_PLUGIN_SYSTEM_PATH_1_0', gst_dep.get_variable('pluginsdir'))
  bench_env.set('GST_REGISTRY', meson.current_build_dir() / 'registry-bench-servo.bin')
  benchmark('servo', bench_servo, env : bench_env, suite : 'servo', timeout : 300,
    depends : gstcolorservo)
endif
