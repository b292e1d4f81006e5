#!/usr/bin/env bash
# Installs everything furbake's tests and demo need on a fresh Debian machine, idempotently:
# lavapipe (CPU Vulkan) for the viewer, Node.js for the Khronos glTF validator, and the
# validator itself (npm ci in tests/validator). Safe to run again; quiet when all is there.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
dpkg -s mesa-vulkan-drivers >/dev/null 2>&1 || need_apt+=(mesa-vulkan-drivers)
dpkg -s libvulkan1 >/dev/null 2>&1 || need_apt+=(libvulkan1)
command -v node >/dev/null 2>&1 || need_apt+=(nodejs)
command -v npm >/dev/null 2>&1 || need_apt+=(npm)
if [ ${#need_apt[@]} -gt 0 ]; then
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  echo "setup: installing ${need_apt[*]}"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

if [ ! -d tests/validator/node_modules/gltf-validator ]; then
  echo "setup: installing the Khronos glTF validator (npm ci in tests/validator)"
  (cd tests/validator && npm ci --silent --no-audit --no-fund)
fi

# Optional extras for individual test files add themselves here.
for extra in tests/*/setup.sh; do
  [ -f "$extra" ] && bash "$extra"
done
exit 0
