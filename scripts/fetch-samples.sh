#!/bin/sh
# Fetch real sample videos for the offline pipeline and its test: Debian's
# python3-mecavideo ships recordings of balls in flight (a yellow tennis ball in
# balle-jbart.mp4). Only the package archive is downloaded and unpacked into
# .cache/samples/ (not installed: its Qt dependencies are not needed).
# Prints the folder. Idempotent.
set -eu
cd "$(dirname "$0")/.."
dest=.cache/samples
if [ -f "$dest/balle-jbart.mp4" ]; then
  echo "$dest"
  exit 0
fi
mkdir -p "$dest"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
( cd "$tmp" && apt-get download python3-mecavideo >/dev/null 2>&1 ) || {
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -q >/dev/null
  ( cd "$tmp" && apt-get download python3-mecavideo >/dev/null )
}
dpkg -x "$tmp"/python3-mecavideo_*.deb "$tmp/x"
cp "$tmp"/x/usr/share/pymecavideo/data/video/balle-jbart.mp4 \
   "$tmp"/x/usr/share/pymecavideo/data/video/balle1-vp9.avi "$dest"/
echo "$dest"
