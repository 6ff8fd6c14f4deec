# Benchmarks: one folder each (bench/<name>/meson.build), built always, run with
# `meson test -C build --benchmark` or directly. Each prints its figures (times and
# ratios against a baseline measured in the same run), never a pass/fail on time.
foreach b : ['classify', 'window', 'ptz', 'servo', 'element', 'loop']
  if fs.exists(b / 'meson.build')
    subdir(b)
  endif
endforeach
