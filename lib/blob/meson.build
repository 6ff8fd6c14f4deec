# lib/blob: append sources to lib_sources, public headers (lib/colorservo/) to lib_headers.
lib_sources += files('blob.cpp', 'update.c')
lib_headers += files('../colorservo/blob.h')
