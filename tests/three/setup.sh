#!/usr/bin/env bash
# Installs what tests/three_port.rs needs on a fresh Debian machine: Debian's Chromium (WebGL on
# SwiftShader), node and npm, three.js + lil-gui for engines/three (its viewer page) and
# puppeteer-core here (`npm ci` in both, from their lock files). Idempotent and quiet.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
engine="$here/../../engines/three"

# Chromium, node and npm come from the stock-viewer test's set-up (one apt step for both).
bash "$here/../stock/setup.sh"

# npm ci only when node_modules is missing or older than the lock file.
install() {
  local dir="$1" probe="$2"
  if [ ! -f "$dir/node_modules/$probe" ] || [ "$dir/package-lock.json" -nt "$dir/node_modules/.package-lock.json" ]; then
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
  fi
  [ -f "$dir/node_modules/$probe" ] || { echo "tests/three/setup.sh: $probe missing after npm ci in $dir" >&2; exit 1; }
}
install "$engine" three/build/three.module.js
install "$here" puppeteer-core/package.json
