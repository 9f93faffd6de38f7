#!/usr/bin/env bash
# Installs every Debian 12 package lol's build, tests, benchmarks and examples need.
# Idempotent: when all are present it installs nothing and needs no network.
set -euo pipefail

packages=(
  cmake ninja-build g++ clang-14 clang-format   # toolchain: g++ 12 and clang 14 both build lol
  libxsimd-dev xtl-dev xtensor-dev            # kernels (xsimd 8.1), the C++ N-d adaptors (xtensor 0.24)
  libgtest-dev libgmock-dev                   # tests
  libbenchmark-dev                            # benchmarks
  libopencv-dev python3-scipy python3-opencv  # the performance comparisons (OpenCV, SciPy)
  libeigen3-dev libpng-dev libplplot-dev plplot-driver-cairo pkg-config  # the reference trainer
  libcli11-dev nlohmann-json3-dev             # its command line and summary.json
  python3 python3-numpy python3-torch python3-pytest  # the Python binding and its tests
  binutils make dpkg-dev                      # packaging tests (nm, readelf, make), dpkg-shlibdeps
  libclang-rt-14-dev valgrind                 # reliability: sanitizer and libFuzzer runtimes, memcheck
)

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "setup: installing ${missing[*]}"
if [[ $(id -u) -ne 0 ]]; then
  sudo=sudo
else
  sudo=
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
