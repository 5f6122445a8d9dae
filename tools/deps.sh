#!/usr/bin/env bash
# Installs the Debian packages Dermis builds and tests with (only the missing ones).
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config clang
  libembree-dev libopenimageio-dev openimageio-tools libopencolorio-dev opencolorio-tools
  libosd-dev libglm-dev libtinygltf-dev libtbb-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "dermis: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
