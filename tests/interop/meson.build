# Interoperation: third-party client libraries from PyPI driving the simulated heads,
# installed by the test script in a venv under the build dir (skip, 77, only when the
# package index cannot be reached). libpelco 1.1 (Pelco-D) is Python 2 only, not used.
ptu_sim = tool_exes['colorservo-ptu-sim']
pypi_client = find_program('pypi-client.sh')
foreach client : ['visca-over-ip', 'pyptzcontroller']
  test('interop/' + client, pypi_client,
    args : [meson.project_source_root(), meson.project_build_root(), client],
    env : test_env, suite : 'interop', timeout : 300, depends : [ptu_sim],
    is_parallel : false)
endforeach

# pantiltsink protocol=onvif against a third-party ONVIF PTZ camera (PyPI ipycam 1.3.0,
# its ONVIF service and digital PTZ; tests/interop/onvif_camera.py).
test('interop/onvif-ipycam', find_program('onvif-camera.sh'),
  args : [meson.project_source_root(), meson.project_build_root()],
  env : test_env, suite : 'interop', timeout : 600, is_parallel : false)
