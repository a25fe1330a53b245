#!/usr/bin/env bash
# Installs every Debian package FlexMap C++ needs (DESIGN.md section 6). Idempotent: packages that
# are already installed are left alone, and apt-get update runs only when something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config
  libtorch-dev
  libopenblas0-pthread
  libgoogle-perftools-dev
  libopencv-dev
  libeigen3-dev
  libyaml-cpp-dev
  libspdlog-dev
  catch2
  libgeos-dev
  nlohmann-json3-dev
  liblz4-dev
  libgloo-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  SUDO="sudo"
fi
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install_deps: done"
