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
