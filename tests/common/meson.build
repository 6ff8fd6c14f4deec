# tests/common: helpers shared by every test area.
#   synth_dep — synth.h/synth.c, a deterministic dichromatic scene renderer
#   (ball + textured background + distractors + shadow, gamma, noise, ground truth).
synth_lib = static_library('cs_synth', 'synth.c', dependencies : [m_dep])
synth_dep = declare_dependency(link_with : synth_lib,
  include_directories : include_directories('.'),
  dependencies : [m_dep])
