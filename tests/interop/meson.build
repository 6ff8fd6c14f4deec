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

# The closed loop around that camera's digital PTZ (a head this project did not write):
# RMS centring error at 10 / 15 / 30 fps, with and without phase 2 (onvif_loop.py).
test('interop/onvif-ipycam-loop', find_program('onvif-camera.sh'),
  args : [meson.project_source_root(), meson.project_build_root(), 'onvif_loop.py'],
  env : test_env, suite : 'interop', timeout : 600, is_parallel : false)

# The closed loop around a Pelco-D head that is not head.h: issue 13's head written in
# Python from the protocol (speed byte to 90 / 60 deg/s, pure integration, separate pan
# and tilt queries), its camera rendered in real time; 5-60 fps, 320x240 and 640x480,
# with and without phase 2 (pelco_d_head_loop.py).
if gst_dep.found()
  test('interop/pelco-d-head-loop', find_program('/usr/bin/python3', 'python3'),
    args : [files('pelco_d_head_loop.py'), meson.project_source_root(),
      meson.project_build_root()],
    env : test_env, suite : 'interop', timeout : 600, is_parallel : false,
    depends : [gstcolorservo, learn_tool])
endif
