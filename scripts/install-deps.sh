#!/bin/sh
# Install every build and test dependency of colorservo from Debian 12's packages.
# Idempotent: packages already present are left alone. Needs root (or sudo).
set -eu

PACKAGES="
  build-essential pkg-config meson ninja-build
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev libgstreamer-plugins-bad1.0-dev
  gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-good
  gstreamer1.0-plugins-bad gstreamer1.0-libav
  libopencv-dev libeigen3-dev libserialport-dev check
  python3-numpy python3-matplotlib python3-venv
  python3-gi gir1.2-gstreamer-1.0 gir1.2-gst-plugins-base-1.0
  clang libclang-rt-14-dev valgrind
"

SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi

missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done

if [ -z "$missing" ]; then
  echo "install-deps: all dependencies present"
  exit 0
fi

echo "install-deps: installing:$missing"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
# shellcheck disable=SC2086
$SUDO apt-get install -y -q --no-install-recommends $missing
