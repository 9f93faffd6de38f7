// Google Benchmark suite: each operator and the fused loss (value alone, value and gradient) on
// DIAMOND's Atari batch (32, 3, 64, 64) at r = 1, 2, 4, 8, on 1 and 2 threads. Bytes processed
// count what must stream: the inputs read and the outputs written.
#include <benchmark/benchmark.h>

#include <lol/lol.hpp>

#include <random>
#include <vector>

namespace {

constexpr int64_t kB = 32, kC = 3, kH = 64, kW = 64, kCount = kB * kC * kH * kW;

// Sprite-like frames: a few rectangles on a background, plus a little noise.
std::vector<float> frames(uint32_t seed, int shift) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pos(0, 56), size(3, 12);
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  std::vector<float> x(kCount, -1.0f);
  for (int64_t b = 0; b < kB; ++b) {
    for (int s = 0; s < 6; ++s) {
      const int top = pos(rng), left = pos(rng), h = size(rng), w = size(rng);
      for (int64_t c = 0; c < kC; ++c) {
        const float v = value(rng);
        for (int i = top; i < top + h && i < kH; ++i)
          for (int j = left + shift; j < left + shift + w && j < kW; ++j)
            if (j >= 0) x[((b * kC + c) * kH + i) * kW + j] = v;
      }
    }
  }
  for (float& v : x)
    v += noise(rng);
  return x;
}

const lol::Shape kShape{kB, kC, kH, kW, lol::Layout::nchw};

void set_counters(benchmark::State& state, int64_t bytes) {
  state.SetBytesProcessed(state.iterations() * bytes);
  state.SetItemsProcessed(state.iterations() * kCount);
  state.SetLabel(lol::simd_target());
}

void BM_Edges(benchmark::State& state) {
  const auto x = frames(1, 0);
  std::vector<float> e(kCount);
  lol::Options o;
  o.num_threads = static_cast<int32_t>(state.range(0));
  for (auto _ : state) {
    lol::edges(o, kShape, x.data(), e.data());
    benchmark::DoNotOptimize(e.data());
  }
  set_counters(state, 2 * kCount * 4);
}
BENCHMARK(BM_Edges)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime();

void BM_Dilate(benchmark::State& state) {
  const auto x = frames(2, 0);
  std::vector<float> out(kCount);
  const auto r = static_cast<int32_t>(state.range(0));
  for (auto _ : state) {
    lol::dilate(kShape, x.data(), r, out.data(), static_cast<int32_t>(state.range(1)));
    benchmark::DoNotOptimize(out.data());
  }
  set_counters(state, 2 * kCount * 4);
}
BENCHMARK(BM_Dilate)
    ->ArgNames({"r", "threads"})
    ->ArgsProduct({{1, 2, 4, 8}, {1, 2}})
    ->UseRealTime();

void BM_Loss(benchmark::State& state) {
  const auto prev = frames(3, 0), pred = frames(3, 2);
  const bool with_grad = state.range(2) != 0;
  std::vector<float> grad(kCount);
  std::vector<int32_t> radius(kB, static_cast<int32_t>(state.range(0)));
  lol::Options o;
  o.num_threads = static_cast<int32_t>(state.range(1));
  lol::LossInputs in;
  in.pred = pred.data();
  in.prev = prev.data();
  in.radius = radius.data();
  lol::LossOutputs out;
  out.grad_pred = with_grad ? grad.data() : nullptr;
  for (auto _ : state) {
    benchmark::DoNotOptimize(lol::loss(o, kShape, in, out));
    benchmark::ClobberMemory();
  }
  set_counters(state, (with_grad ? 3 : 2) * kCount * 4);
}
BENCHMARK(BM_Loss)
    ->ArgNames({"r", "threads", "grad"})
    ->ArgsProduct({{1, 2, 4, 8}, {1, 2}, {0, 1}})
    ->UseRealTime();

}  // namespace
