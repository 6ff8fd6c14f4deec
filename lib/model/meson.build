# lib/model: append sources to lib_sources, public headers (lib/colorservo/) to lib_headers.
lib_sources += files('learn.cpp', 'modelfile.c', 'patch.c', 'update.c')
lib_headers += files('../colorservo/model.h')
