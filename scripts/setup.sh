#!/usr/bin/env bash
# Installs the Debian 12 packages primrecon needs (only those missing; `apt-get update` only when
# an install needs it) and builds the project.
#   scripts/setup.sh              Release build in build/
#   scripts/setup.sh --sanitize   ASan + UBSan build in build-asan/
#   scripts/setup.sh --no-build   packages only
# SPDX-License-Identifier: GPL-3.0-or-later
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libnanoflann-dev libtbb-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libopen3d-dev liblbfgspp-dev libcli11-dev libfmt-dev libspdlog-dev nlohmann-json3-dev
  libgtest-dev libgmsh-dev
  clang libclang-rt-14-dev
  python3-matplotlib python3-numpy
)

mode=release
for arg in "$@"; do
  case "$arg" in
    --sanitize) mode=sanitize ;;
    --no-build) mode=none ;;
    *) echo "usage: $0 [--sanitize|--no-build]" >&2; exit 2 ;;
  esac
done

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  if ! "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"; then
    "${sudo_cmd[@]}" apt-get update -q
    "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
  fi
fi

jobs=$(nproc)
case "$mode" in
  release)
    cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
    cmake --build build -j "$jobs"
    ;;
  sanitize)
    cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1" -DPRIMRECON_SANITIZE=ON
    cmake --build build-asan -j "$jobs"
    ;;
esac
