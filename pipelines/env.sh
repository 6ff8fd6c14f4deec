# Sourced by the pipeline scripts: use the plugin and tools of a build tree
# (uninstalled) when one exists, else the installed ones.
#   BUILD=build (default: <source>/build)
CS_SRC=${CS_SRC:-$(cd "$(dirname "$0")/.." && pwd)}
CS_BUILD=${BUILD:-$CS_SRC/build}
case "$CS_BUILD" in /*) ;; *) CS_BUILD=$CS_SRC/$CS_BUILD ;; esac
if [ -d "$CS_BUILD/plugins" ]; then
  export GST_PLUGIN_PATH="$CS_BUILD/plugins${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
  export PATH="$CS_BUILD/tools:$PATH"
  export LD_LIBRARY_PATH="$CS_BUILD/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
fi
CS_TOOLS=$CS_SRC/tools
PY=/usr/bin/python3

# The mp4 output of the scripts, followed by location=FILE: fragmented (a fragment
# every second) and written unbuffered, so a pipeline that is killed (SIGTERM, SIGKILL,
# a crash) leaves a playable file up to its last fragment. To stop cleanly instead,
# press Ctrl-C or send SIGINT: gst-launch -e then sends EOS and finishes the file.
CS_MP4OUT="mp4mux fragment-duration=1000 ! filesink buffer-mode=unbuffered"

# A free TCP port on 127.0.0.1 (the kernel picks it).
free_port () {
  $PY -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# The video encoder of the annotated outputs (ENCODER overrides): x264enc
# (gstreamer1.0-plugins-ugly) when installed, else libav's MPEG-4 part 2 encoder;
# openh264enc is avoided, it prints a spurious "cmInitParaError" on every run.
if [ -n "${ENCODER:-}" ]; then
  CS_ENCODER=$ENCODER
elif gst-inspect-1.0 --exists x264enc 2>/dev/null; then
  CS_ENCODER="x264enc speed-preset=veryfast bitrate=4000 ! h264parse"
elif gst-inspect-1.0 --exists avenc_mpeg4 2>/dev/null; then
  CS_ENCODER="avenc_mpeg4 bitrate=4000000"
else
  CS_ENCODER="openh264enc bitrate=4000000 ! h264parse"
fi

# "FRAMES WIDTH HEIGHT" of a video file (frames = duration × frame rate), empty when
# it cannot be told.
cs_video_info () {
  $PY - "$1" 2>/dev/null <<'PY' || true
import sys
import gi
gi.require_version("Gst", "1.0"); gi.require_version("GstPbutils", "1.0")
from gi.repository import Gst, GstPbutils
Gst.init(None)
info = GstPbutils.Discoverer.new(10 * Gst.SECOND).discover_uri(Gst.filename_to_uri(sys.argv[1]))
v = info.get_video_streams()
if v and info.get_duration() > 0 and v[0].get_framerate_num() > 0:
    print(round(info.get_duration() / Gst.SECOND * v[0].get_framerate_num()
                / v[0].get_framerate_denom()), v[0].get_width(), v[0].get_height())
PY
}

# Progress of a pipeline that writes one CSV row per frame (targetservo telemetry):
# once a second to stderr "N/TOTAL frames (P %), F fps, T s left" (TOTAL may be empty:
# then "N frames, F fps"). cs_progress_start CSV [TOTAL]; cs_progress_stop.
CS_PROGRESS_PID=
cs_progress_start () {
  (
    csv=$1 total=${2:-} t0=$(date +%s)
    while sleep 1; do
      [ -f "$csv" ] || continue
      n=$(($(wc -l < "$csv") - 1)); [ "$n" -ge 0 ] || n=0
      dt=$(($(date +%s) - t0)); [ "$dt" -gt 0 ] || dt=1
      awk -v n="$n" -v tot="$total" -v dt="$dt" 'BEGIN {
        fps = n / dt
        if (tot > 0) {
          left = fps > 0 ? (tot - n) / fps : 0; if (left < 0) left = 0
          printf "progress: %d/%d frames (%.0f %%), %.1f fps, %.0f s left\n", n, tot, 100 * n / tot, fps, left
        } else
          printf "progress: %d frames, %.1f fps\n", n, fps
      }' >&2
    done
  ) &
  CS_PROGRESS_PID=$!
}
cs_progress_stop () {
  if [ -n "$CS_PROGRESS_PID" ]; then
    kill "$CS_PROGRESS_PID" 2>/dev/null || true
    wait "$CS_PROGRESS_PID" 2>/dev/null || true
    CS_PROGRESS_PID=
  fi
}
