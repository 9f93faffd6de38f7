#!/usr/bin/env bash
# Regenerates docs/performance.md: lol's Google Benchmark suite once per SIMD target, the OpenCV
# comparison (dilation, distance transform, streaming bound), the ratios timed in pairs
# (lol_bench_pairs: threads, streaming bound, flatness in r, cv::dilate), the PyTorch and SciPy
# comparisons through the Python binding, all in this run on this machine. Takes about six
# minutes. The repetitions of every benchmark are interleaved at random, so that the machine's
# slow drifts (it is shared) fall on all of them alike and the ratios between them stay fair.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build=build/release
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)"
out=build/performance
mkdir -p "$out"
# Five repetitions on the best target (its numbers are the goals'), three on the others.
for target in scalar sse2 avx2 avx512; do
  echo "== lol_bench, LOL_SIMD=$target"
  repetitions=3
  [ "$target" = avx512 ] && repetitions=5
  LOL_SIMD=$target "$build/benchmarks/lol_bench" --benchmark_repetitions=$repetitions \
    --benchmark_enable_random_interleaving=true \
    --benchmark_report_aggregates_only=true --benchmark_min_time=0.1 \
    --benchmark_out="$out/lol_bench_$target.json" --benchmark_out_format=json >/dev/null
done
echo "== lol_bench_opencv"
"$build/benchmarks/lol_bench_opencv" --benchmark_repetitions=5 \
  --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true --benchmark_out="$out/opencv.json" \
  --benchmark_out_format=json >/dev/null
echo "== lol_bench_pairs"
# The goals that compare lol with itself, the machine or OpenCV, each pair timed in interleaved
# rounds.
"$build/benchmarks/lol_bench_pairs" --json "$out/pairs.json" >"$out/pairs.txt"
export PYTHONPATH="$PWD/bindings/python" LOL_LIBRARY="$PWD/$build/liblol.so"
echo "== PyTorch comparison"
# PyTorch's OpenMP threads would otherwise spin after its operations on the cores lol's threads
# need (docs/loss.md, "Determinism and SIMD"): what a user running both on several threads
# should set.
OMP_WAIT_POLICY=PASSIVE /usr/bin/python3 benchmarks/compare_pytorch.py --repeats 15 \
  --json "$out/pytorch.json" \
  >"$out/pytorch.md"
echo "== SciPy comparison"
/usr/bin/python3 benchmarks/compare_scipy.py >"$out/scipy.md"
/usr/bin/python3 benchmarks/make_performance_md.py "$out" docs/performance.md
echo "wrote docs/performance.md"
