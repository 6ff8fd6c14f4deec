# lib/control: append sources to lib_sources, public headers (lib/colorservo/) to lib_headers.
# camera intrinsics and α/β (eq. 14–17), ARX identification (eq. 23–34), Kalman current
# observer (eq. 35–36), pole placement + PI (eq. 37–45, 3.2), the two-phase servo,
# localisation (3.6) and the head+camera+target plant used by tests and the simulator.
lib_sources += files('camera.cpp', 'ident.c', 'kalman.c', 'control.c', 'servo.c',
                     'locate.c', 'plant.c', 'delay.c', 'pose.c')
lib_headers += files('../colorservo/camera.h', '../colorservo/ident.h',
                     '../colorservo/kalman.h', '../colorservo/control.h',
                     '../colorservo/servo.h', '../colorservo/locate.h',
                     '../colorservo/plant.h', '../colorservo/delay.h',
                     '../colorservo/pose.h')
