# Benchmarks: built always, run with `meson test -C build --benchmark` or directly.
# Each prints its figures (times, ratios against a baseline measured in the same run).
