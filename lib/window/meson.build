# lib/window: append sources to lib_sources, public headers (lib/colorservo/) to lib_headers.
lib_sources += files('window.c')
lib_headers += files('../colorservo/window.h')
