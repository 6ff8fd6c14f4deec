# lib/sim: append sources to lib_sources, public headers (lib/colorservo/) to lib_headers.
# Spectra (generated from ../shared/data/spectra by gen-spectra.py, committed) and
# the scene renderer of the simulated pan-tilt camera.
lib_sources += files('spectra.c', 'spectra-data.c', 'scene.c')
lib_headers += files('../colorservo/spectra.h', '../colorservo/scene.h')
