#!/usr/bin/env bash
# Installs, with apt, what the web tests need and the machine lacks: Mesa's lavapipe (the
# Vulkan driver that lets wgpu render on a machine without a GPU, for the egui_kittest tests),
# Debian's Chromium (the end-to-end test) and Node.js. Quiet and idempotent.
set -euo pipefail

need=()
dpkg -s mesa-vulkan-drivers >/dev/null 2>&1 || need+=(mesa-vulkan-drivers)
dpkg -s libvulkan1 >/dev/null 2>&1 || need+=(libvulkan1)
[ -x /usr/bin/chromium ] || need+=(chromium)
command -v node >/dev/null 2>&1 || need+=(nodejs)
command -v npm >/dev/null 2>&1 || need+=(npm)
[ ${#need[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "error: the web tests need these Debian packages: ${need[*]}; run as root or install sudo" >&2
  exit 1
fi
echo "installing ${need[*]} with apt-get"
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
