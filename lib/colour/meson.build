# lib/colour: append sources to lib_sources, public headers (lib/colorservo/) to lib_headers.
# colour.c   — l1l2l3 (eq. 2), chroma, region conversion, gray-world / white-patch,
#              fixed HSV-threshold baseline
# classify.c — per-pixel MAP over lighting conditions (eq. 10–12), illumination map,
#              target prior, background histogram, quantised-RGB candidate table
# noise.c    — sensor-noise estimate (σ at code 128, exponent) from flat areas, for
#              the classifier's noise_sigma / noise_exponent
lib_sources += files('colour.c', 'classify.c', 'noise.c')
lib_headers += files('../colorservo/colour.h', '../colorservo/classify.h',
  '../colorservo/noise.h')
