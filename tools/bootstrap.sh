#!/usr/bin/env bash
# One-time set-up, called by `make demo` and `make test`: system libraries
# Open3D needs, then the virtual environment with o3dbody and its test tools.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
PY=${PYTHON:-$(command -v python3.11 || command -v python3)}

need=()
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
have_lib 'libusb-1.0.so.0' || need+=(libusb-1.0-0)
have_lib 'libGL.so.1' || need+=(libgl1)
have_lib 'libEGL.so.1' || need+=(libegl1)
# Headless rendering (o3dbody render): Mesa's EGL vendor library and its
# software rasteriser (swrast/llvmpipe DRI driver) behind libEGL.
have_lib 'libEGL_mesa.so.0' || need+=(libegl-mesa0)
compgen -G '/usr/lib/*/dri/swrast_dri.so' >/dev/null || compgen -G '/usr/lib*/dri/swrast_dri.so' >/dev/null \
  || need+=(libgl1-mesa-dri)
have_lib 'libgomp.so.1' || need+=(libgomp1)
"$PY" -c 'import ensurepip, venv' 2>/dev/null || need+=(python3-venv)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "o3dbody setup: installing system packages: ${need[*]}"
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
  else
    echo "o3dbody setup: missing system packages; run: sudo apt-get install -y ${need[*]}" >&2
    exit 1
  fi
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "o3dbody setup: creating $VENV with $PY"
  "$PY" -m venv "$VENV"
fi
# pip's chatter goes to a log, shown only when the install fails.
log="$VENV/pip-install.log"
if ! { "$VENV/bin/python" -m pip install --upgrade pip &&
       "$VENV/bin/python" -m pip install -e '.[test]'; } >"$log" 2>&1; then
  cat "$log" >&2
  echo "o3dbody setup: pip install failed (log above, also in $log)" >&2
  exit 1
fi
"$VENV/bin/python" -c 'import open3d, o3dbody' 
# The Khronos glTF validator the tests run on body.glb (npm gltf-validator,
# pinned in tools/package-lock.json); without node the tests skip it.
if command -v npm >/dev/null && [ ! -d tools/node_modules/gltf-validator ]; then
  npm ci --prefix tools --no-audit --no-fund >>"$log" 2>&1 \
    || echo "o3dbody setup: 'npm ci --prefix tools' failed (glTF validator; log in $log)" >&2
fi
touch "$VENV/.o3dbody-installed"
