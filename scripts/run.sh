#!/usr/bin/env bash
# lol's main job: installs what is missing, builds (Release), and runs the synthetic-pair example,
# which prints the loss and its gradient on a batch of sprite transitions.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$(nproc)"
build/release/examples/lol_synthetic_pair
