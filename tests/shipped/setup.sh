#!/usr/bin/env bash
# Installs what tests/shipped.rs needs: gltf-transform (npm ci here, from the lock file), which
# makes the quantized, meshopt, Draco and WebP variants of the shared assets that the test
# bakes. node and npm come from tests/setup.sh. Idempotent and quiet.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
probe="$here/node_modules/@gltf-transform/cli/package.json"
if [ ! -f "$probe" ] || [ "$here/package-lock.json" -nt "$here/node_modules/.package-lock.json" ]; then
  (cd "$here" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi
[ -f "$probe" ] || { echo "tests/shipped/setup.sh: gltf-transform missing after npm ci" >&2; exit 1; }
