#!/bin/sh
# Interoperation: pantiltsink protocol=onvif driving a third-party ONVIF PTZ camera,
# PyPI's ipycam (its ONVIF service and digital-PTZ controller, onvif_camera.py),
# installed in a venv under the build dir; skips (77) only when the package index
# cannot be reached.
#   onvif-camera.sh SOURCE_DIR BUILD_DIR [SCRIPT]
#   SCRIPT: onvif_pantiltsink.py (default: the element against the camera's PTZ) or
#   onvif_loop.py (the closed loop through the camera's digital PTZ)
set -eu
src=$1
build=$2
script=${3:-onvif_pantiltsink.py}
dir=$build/tests/interop
mkdir -p "$dir"
. "$src/tests/interop/pypi-venv.sh"
pypi_install "$dir/venv-ipycam" ipycam==1.3.0 ipycam
exec "$dir/venv-ipycam/bin/python" "$src/tests/interop/$script" "$src" "$build"
