#!/bin/sh
# Interoperation: a third-party client library from PyPI against colorservo-ptu-sim.
# The library is installed in a venv under the build dir; the test skips (77) only
# when the package index cannot be reached.
#   pypi-client.sh SOURCE_DIR BUILD_DIR CLIENT
#   CLIENT: visca-over-ip (VISCA over IP, UDP) or pyptzcontroller (Pelco-D, TCP)
set -eu
src=$1
build=$2
client=$3
case $client in
  visca-over-ip) pkg=visca-over-ip==0.5.2; mod=visca_over_ip; proto=visca-ip
    # The library binds the camera's port on this machine for its inquiry socket: the
    # head listens on another loopback address.
    host=127.0.0.2; transport=--udp ;;
  pyptzcontroller) pkg=pyptzcontroller==0.1.2; mod=ptz_control_lib; proto=pelco-d
    host=127.0.0.1; transport=--tcp ;;
  *) echo "unknown client $client"; exit 1 ;;
esac
dir=$build/tests/interop
venv=$dir/venv
mkdir -p "$dir"

. "$src/tests/interop/pypi-venv.sh"
pypi_install "$venv" "$pkg" "$mod"

log=$dir/$client-sim.log
out=$dir/$client-sim.out
rm -f "$log" "$out"
if [ "$transport" = --udp ]; then
  # A port free on the wildcard address too (the library binds it there).
  port=$("$venv/bin/python" -c "import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(('', 0)); print(s.getsockname()[1])")
else
  port=0
fi
"$build/tools/colorservo-ptu-sim" --protocol $proto $transport "$port" --host "$host" \
  --log "$log" --duration 120 >"$out" &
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
port=$(sed -n 's/^listening [a-z]* [0-9.]*:\([0-9]*\) .*/\1/p' "$out")
case $client in
  visca-over-ip)
    "$venv/bin/python" "$src/tests/interop/visca_over_ip_client.py" "$host" "$port" "$log" ;;
  pyptzcontroller)
    "$venv/bin/python" "$src/tests/interop/pelco_d_client.py" "$port" "$log" ;;
esac
