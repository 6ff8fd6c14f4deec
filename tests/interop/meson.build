# Interoperation: third-party client libraries from PyPI driving the simulated heads,
# installed by the test script in a venv under the build dir (skip, 77, only when the
# package index cannot be reached). Pelco-D: libpelco 1.1 is Python 2 only, not used.
ptu_sim = tool_exes['colorservo-ptu-sim']
test('interop/visca-over-ip', find_program('visca-over-ip.sh'),
  args : [meson.project_source_root(), meson.project_build_root()],
  env : test_env, suite : 'interop', timeout : 300, depends : [ptu_sim])
