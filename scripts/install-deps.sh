#!/usr/bin/env bash
# Installs libect's build and test dependencies from Debian 12 packages.
set -euo pipefail
packages=(
  g++ cmake make pkg-config
  libeigen3-dev libfftw3-dev libhdf5-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  libcairo2-dev libpng-dev libssl-dev zlib1g-dev libdeflate-dev
  libopenblas-openmp-dev
  libgtest-dev libbenchmark-dev
  python3 python3-h5py python3-numpy python3-pytest python3-venv python3-setuptools
  python3-dev pybind11-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
