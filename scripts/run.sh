#!/usr/bin/env bash
# lol's main job: installs what is missing, builds (Release), and runs the reference trainer with
# its defaults (an EDM world model on a mini-Breakout, trained with and without the locality loss,
# 3 seeds each), which writes report/ (report.md, summary.json, PNG figures). Extra arguments go
# to the trainer (e.g. --quick, --out DIR, --steps N).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$(nproc)"
build/release/examples/trainer/lol_reference_trainer --out report "$@"
