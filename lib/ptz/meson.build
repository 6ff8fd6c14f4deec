# lib/ptz: append sources to lib_sources, public headers (lib/colorservo/) to lib_headers.
lib_sources += files('codec.c', 'server.c', 'serve.c', 'link.c', 'guard.c')
lib_headers += files('../colorservo/ptz.h', '../colorservo/ptzserver.h',
                     '../colorservo/link.h', '../colorservo/ptguard.h')
