#!/usr/bin/env bash
# Installs every build, test and plotting dependency of flexarm from Debian 12 packages.
# Idempotent and non-interactive: safe to run on every build. Must run as root (or with sudo).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev
  libsundials-dev
  coinor-libipopt-dev
  libnlopt-cxx-dev libnlopt-dev
  libceres-dev
  libcli11-dev
  libyaml-cpp-dev
  nlohmann-json3-dev
  libfmt-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libopenblas-dev liblapack-dev liblapacke-dev
  gnuplot-nox
  clang libclang-rt-14-dev
  libslicot-dev
  slurm-wlm munge
  python3-dev pybind11-dev python3-numpy python3-pytest
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
