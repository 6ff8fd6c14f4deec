# tests/interop/pypi-venv.sh — sourced: installs a PyPI package into a venv under the
# build dir for the interop tests. pypi_install VENV PKG MODULE: returns when MODULE
# imports; exits 77 (skip) only when the package index cannot be reached at all, 1
# when it answers but the install fails.
pypi_install () {
  venv=$1 pkg=$2 mod=$3
  if "$venv/bin/python" -c "import $mod" 2>/dev/null; then
    return 0
  fi
  if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv" || { echo "python3 -m venv failed (python3-venv missing?)"; exit 1; }
  fi
  if ! out=$("$venv/bin/pip" install --disable-pip-version-check -q "$pkg" 2>&1); then
    echo "$out"
    # Skip only when the index pip uses cannot be reached at all; an index that
    # answers but does not give the package is a failure.
    index=${PIP_INDEX_URL:-$("$venv/bin/pip" config get global.index-url 2>/dev/null ||
      echo https://pypi.org/simple)}
    if ! "$venv/bin/python" - "$index" <<'PY'
import sys, urllib.error, urllib.request
try:
    urllib.request.urlopen(sys.argv[1].rstrip("/") + "/", timeout=15).close()
except urllib.error.HTTPError:
    pass                      # it answered
except Exception as e:
    print(f"index {sys.argv[1]} unreachable: {e}")
    sys.exit(1)
PY
    then
      echo "SKIP: the package index is unreachable"; exit 77
    fi
    echo "pip install $pkg failed (the index $index answers)"; exit 1
  fi
}
