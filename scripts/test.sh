#!/usr/bin/env bash
# Installs what is missing, builds lol with g++ 12 and with clang 14 (warnings are errors in both),
# and runs every test of each build: the whole suite once per SIMD target, the examples.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

jobs=$(nproc)
for compiler in g++ clang++-14; do
  dir=build/test-${compiler%%-*}
  echo "== ${compiler}: configure, build, test (${dir})"
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$compiler" \
    -DCMAKE_C_COMPILER="$([[ $compiler == g++ ]] && echo gcc || echo clang-14)" >/dev/null
  cmake --build "$dir" -j "$jobs"
  ctest --test-dir "$dir" --output-on-failure -j "$jobs"
done
