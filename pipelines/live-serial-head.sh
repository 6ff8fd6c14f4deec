#!/bin/sh
# A live camera on a real pan-tilt head over a serial line.
#
#   pipelines/live-serial-head.sh MODEL [DEVICE] [PROTOCOL]
#
# MODEL: a model learned with colorservo-learn or colorclassify learn=true.
# DEVICE: /dev/ttyUSB0 (default) or tcp://host:port for a ser2net bridge.
# PROTOCOL: pelco-d (default), pelco-p, visca, visca-ip, flir-ptu, maestro.
# Environment: CAMERA (v4l2 device, /dev/video0), ADDRESS (1), BAUD (2400 for Pelco,
# 9600 for VISCA and PTU), DIAMETER (0.2 m), HFOV (58 deg), OUT (telemetry folder).
# The soft limits of pantiltsink (pan-min/-max, tilt-min/-max, max-*-rate) are the
# last word on where the head may go: set them for your installation.
set -eu
. "$(dirname "$0")/env.sh"
MODEL=${1:?usage: live-serial-head.sh MODEL [DEVICE] [PROTOCOL]}
DEVICE=${2:-/dev/ttyUSB0}
PROTOCOL=${3:-pelco-d}
CAMERA=${CAMERA:-/dev/video0}
ADDRESS=${ADDRESS:-1}
case $PROTOCOL in pelco-*) BAUD=${BAUD:-2400} ;; *) BAUD=${BAUD:-9600} ;; esac
OUT=${OUT:-$CS_SRC/out/live}
mkdir -p "$OUT"
exec gst-launch-1.0 -e v4l2src device="$CAMERA" ! videoconvert ! video/x-raw,format=BGRx \
  ! windowcrop ! colorclassify model="$MODEL" update=true display=overlay \
  ! targetservo name=servo target-diameter="${DIAMETER:-0.2}" hfov="${HFOV:-58}" \
      telemetry="$OUT/telemetry.csv" \
  ! videoconvert ! autovideosink sync=false \
  servo.control ! queue max-size-buffers=2 leaky=downstream \
  ! pantiltsink device="$DEVICE" protocol="$PROTOCOL" address="$ADDRESS" baud="$BAUD" \
      pan-min=-90 pan-max=90 tilt-min=-30 tilt-max=30 query-rate=10
