#!/usr/bin/env bash
# Installs Gridlight's build and test dependencies from Debian 12 packages.
# Skips apt entirely when everything is already present, so repeated runs are fast.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ninja-build
  libopencv-dev libopencv-contrib-dev
  libeigen3-dev libglm-dev
  libegl-dev libgl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri libosmesa6-dev libgbm-dev
  libv4l-dev libturbojpeg0-dev
  libassimp-dev libcli11-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  abigail-tools clang libclang-rt-14-dev
  libsdl2-dev xvfb xdotool x11-apps
  python3
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
