#!/usr/bin/env bash
# Installs everything fixlag needs to build and test on Debian 12 (run as root).
# README.md and .ci/run both use this, so the list lives only here.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
packages=(
  build-essential cmake
  libeigen3-dev libsuitesparse-dev
  libnlopt-dev libnlopt-cxx-dev
  libcli11-dev nlohmann-json3-dev
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
  libceres-dev
)
apt-get update
apt-get install -y --no-install-recommends "${packages[@]}"
