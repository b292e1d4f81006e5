#!/usr/bin/env bash
# Installs what tests/stock_viewer.rs needs on a fresh Debian machine: Debian's Chromium (WebGL on
# SwiftShader), three.js and puppeteer-core (`npm ci` in tests/stock; node and npm from Debian when missing).
# Idempotent and quiet: does nothing when everything is there. CI: `bash tests/stock/setup.sh`,
# then `FURBAKE_REQUIRE_STOCK=1 cargo test --test stock_viewer`.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

pkgs=()
[ -x /usr/bin/chromium ] || command -v chromium >/dev/null 2>&1 || pkgs+=(chromium)
command -v node >/dev/null 2>&1 || pkgs+=(nodejs)
command -v npm >/dev/null 2>&1 || pkgs+=(npm)
if [ ${#pkgs[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq "${pkgs[@]}" >/dev/null
fi

# npm ci only when node_modules is missing or older than the lock file.
if [ ! -f "$here/node_modules/three/build/three.module.js" ] || [ ! -d "$here/node_modules/puppeteer-core" ] || [ ! -d "$here/node_modules/puppeteer-core" ] ||
   [ "$here/package-lock.json" -nt "$here/node_modules/.package-lock.json" ]; then
  (cd "$here" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi

[ -f "$here/node_modules/three/build/three.module.js" ] || { echo "setup.sh: three.js missing after npm ci" >&2; exit 1; }
[ -d "$here/node_modules/puppeteer-core" ] || { echo "setup.sh: puppeteer-core missing after npm ci" >&2; exit 1; }
[ -d "$here/node_modules/puppeteer-core" ] || { echo "setup.sh: puppeteer-core missing after npm ci" >&2; exit 1; }
