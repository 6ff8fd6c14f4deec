# Embedding examples (tests/examples runs them): a Python/GI app and a C app that run
# a pipeline and print the target per frame from the metas and the element messages.
# The C one is built, not installed; both sources are installed with the reference.
example_track = executable('colorservo-example-track', 'track.c',
  dependencies : [gst_dep, gstvideo_dep])
install_data('track.py', 'track.c', install_dir : cs_docdir / 'examples')
