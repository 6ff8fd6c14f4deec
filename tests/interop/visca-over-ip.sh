#!/bin/sh
# Interoperation: the visca-over-ip client library (PyPI) against colorservo-ptu-sim
# speaking VISCA over IP. The library is installed in a venv under the build dir; the
# test skips (77) only when the package index cannot be reached.
#   visca-over-ip.sh SOURCE_DIR BUILD_DIR
set -eu
src=$1
build=$2
venv=$build/tests/interop/venv
pkg=visca-over-ip==0.5.2
mkdir -p "$build/tests/interop"

if ! "$venv/bin/python" -c "import visca_over_ip" 2>/dev/null; then
  python3 -m venv "$venv" || { echo "python3 -m venv failed (python3-venv missing?)"; exit 1; }
  if ! out=$("$venv/bin/pip" install --disable-pip-version-check -q "$pkg" 2>&1); then
    echo "$out"
    case $out in
      *NewConnectionError*|*"Temporary failure in name resolution"*|*"Network is unreachable"*|\
      *"Max retries exceeded"*|*"Could not fetch URL"*|*"ProxyError"*|*"timed out"*)
        echo "SKIP: the package index is unreachable"; exit 77 ;;
    esac
    echo "pip install $pkg failed"; exit 1
  fi
fi

host=127.0.0.2      # visca-over-ip binds the camera's port on this machine for itself
port=$("$venv/bin/python" -c "import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(('', 0)); print(s.getsockname()[1])")
log=$build/tests/interop/visca-ip-sim.log
out=$build/tests/interop/visca-ip-sim.out
rm -f "$log" "$out"
"$build/tools/colorservo-ptu-sim" --protocol visca-ip --udp "$port" --host "$host" \
  --log "$log" --duration 60 >"$out" &
sim=$!
trap 'kill $sim 2>/dev/null || true; wait $sim 2>/dev/null || true' EXIT
i=0
until grep -q listening "$out" 2>/dev/null; do
  i=$((i + 1))
  if [ $i -gt 100 ] || ! kill -0 $sim 2>/dev/null; then
    echo "colorservo-ptu-sim did not start"; cat "$out"; exit 1
  fi
  sleep 0.05
done
cat "$out"
"$venv/bin/python" "$src/tests/interop/visca_over_ip_client.py" "$host" "$port" "$log"
