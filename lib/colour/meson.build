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
# classify_avx512.c — phases 1 and 2 with AVX-512 (F, BW, VBMI, VPOPCNTDQ), compiled with
#              those flags alone; classify.c calls it when the CPU has them
#              (CS_HAVE_AVX512_PATH, runtime check at create time)
avx512_args = ['-mavx512f', '-mavx512bw', '-mavx512vl', '-mavx512vbmi',
  '-mavx512vpopcntdq']
if host_machine.cpu_family() == 'x86_64' and cc.has_multi_arguments(avx512_args)
  classify_avx512 = static_library('cs-classify-avx512', 'classify_avx512.c',
    c_args : avx512_args + ['-ffp-contract=off'], pic : true, install : false)
  lib_deps += declare_dependency(compile_args : '-DCS_HAVE_AVX512_PATH=1',
    link_whole : classify_avx512)
endif
