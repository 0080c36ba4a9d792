#!/usr/bin/env bash
# Installs every Debian 12 package the project needs, skipping those already present.
# Run as root (or through sudo) on Debian 12 (bookworm).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libpng-dev
  libembree-dev
  libsuitesparse-dev
  libbullet-dev
  libbenchmark-dev
  libgtest-dev libgmock-dev
  nlohmann-json3-dev
  libcli11-dev
  libfftw3-dev
  clang-14 libclang-rt-14-dev llvm-14
  libssl-dev
  # The Python module (python/) and its tests and examples: Debian's interpreter, no PyPI.
  python3-dev python3-numpy pybind11-dev python3-pytest python3-matplotlib
  slurm-wlm munge python3  # datasets/slurm/ and its test on a throw-away single-node cluster
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
