#!/usr/bin/env bash
# Installs pip's `bpy` (Blender 5 as a Python module, ~370 MB) for tests/blender_port.rs.
# Idempotent: a quick metadata check when the pinned version is there. The wheel is built for
# CPython 3.11 only, so this needs python3 = 3.11 (or FURBAKE_PYTHON pointing at one).
set -euo pipefail
BPY_VERSION=5.0.1
py="${FURBAKE_PYTHON:-python3}"
have=$("$py" -c 'import importlib.metadata as m; print(m.version("bpy"))' 2>/dev/null || true)
if [ "$have" = "$BPY_VERSION" ]; then
  exit 0
fi
pyver=$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
if [ "$pyver" != "3.11" ]; then
  echo "setup: bpy $BPY_VERSION needs Python 3.11; $py is $pyver (set FURBAKE_PYTHON)" >&2
  exit 1
fi
echo "setup: installing bpy $BPY_VERSION (Blender as a Python module) with pip"
"$py" -m pip install --quiet --disable-pip-version-check --no-input "bpy==$BPY_VERSION"
