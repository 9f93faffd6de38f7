#!/usr/bin/env bash
# Installs what is missing, builds lol with g++ 12 and with clang 14 (warnings are errors in both),
# and runs every test of each build: the whole suite once per SIMD target, the examples; then the
# Python binding's tests.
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

# The Python binding (ctypes over the C ABI), with Debian's python3-torch and python3-numpy.
echo "== python: pytest bindings/python against build/test-g++/liblol.so"
LOL_LIBRARY="$PWD/build/test-g++/liblol.so" PYTHONPATH="$PWD/bindings/python" \
  /usr/bin/python3 -m pytest -q -p no:cacheprovider bindings/python
scripts/test_reliability.sh  # sanitizers (ASan+UBSan, TSan) and fuzzing: docs/reliability.md
