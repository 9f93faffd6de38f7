// Google Benchmark suite: each operator, its vector-Jacobian product, and the fused loss (value
// alone, value and gradient) on DIAMOND's Atari batch (32, 3, 64, 64) at r = 1, 2, 4, 8, and on (8,
// 3, 256, 256) and (1, 3, 1024, 1024) at r = 4, on 1 and 2 threads. LOL_SIMD selects the target of
// a run. Bytes processed count what must stream: the inputs read and the outputs written.
#include <benchmark/benchmark.h>

#include <lol/lol.hpp>

#include <map>
#include <vector>

#include "bench_data.hpp"

namespace {

// The benchmarked shapes, by index (the first benchmark argument).
const lol::Shape kShapes[] = {{32, 3, 64, 64, lol::Layout::nchw},
                              {8, 3, 256, 256, lol::Layout::nchw},
                              {1, 3, 1024, 1024, lol::Layout::nchw}};

int64_t count(const lol::Shape& s) {
  return s.batch * s.channels * s.height * s.width;
}

// The sprite frames of bench_data.hpp, cached per shape and shift.
const std::vector<float>& frames(int shape, int shift) {
  static std::map<std::pair<int, int>, std::vector<float>> cache;
  auto& x = cache[{shape, shift}];
  if (x.empty())
    x = lol_bench::sprite_frames(kShapes[shape], static_cast<uint32_t>(shape + 1), shift);
  return x;
}

void set_counters(benchmark::State& state, const lol::Shape& s, int64_t tensors) {
  state.SetBytesProcessed(state.iterations() * tensors * count(s) * 4);
  state.SetItemsProcessed(state.iterations() * count(s));
  state.SetLabel(lol::simd_target());
}

void BM_Edges(benchmark::State& state) {
  const lol::Shape& s = kShapes[state.range(0)];
  const auto& x = frames(static_cast<int>(state.range(0)), 0);
  std::vector<float> e(x.size());
  lol::Options o;
  o.num_threads = static_cast<int32_t>(state.range(1));
  for (auto _ : state) {
    lol::edges(o, s, x.data(), e.data());
    benchmark::DoNotOptimize(e.data());
  }
  set_counters(state, s, 2);
}

void BM_Dilate(benchmark::State& state) {
  const lol::Shape& s = kShapes[state.range(0)];
  const auto& x = frames(static_cast<int>(state.range(0)), 0);
  std::vector<float> out(x.size());
  const auto r = static_cast<int32_t>(state.range(1));
  for (auto _ : state) {
    lol::dilate(s, x.data(), r, out.data(), static_cast<int32_t>(state.range(2)));
    benchmark::DoNotOptimize(out.data());
  }
  set_counters(state, s, 2);
}

// The vector-Jacobian products: the forward pass they need (E's factors, the dilation's arg-max)
// is part of each call.
void BM_EdgesBackward(benchmark::State& state) {
  const lol::Shape& s = kShapes[state.range(0)];
  const auto& x = frames(static_cast<int>(state.range(0)), 0);
  const auto& seed = frames(static_cast<int>(state.range(0)), 2);
  std::vector<float> grad(x.size());
  lol::Options o;
  o.num_threads = static_cast<int32_t>(state.range(1));
  for (auto _ : state) {
    lol::edges_backward(o, s, x.data(), seed.data(), grad.data());
    benchmark::DoNotOptimize(grad.data());
  }
  set_counters(state, s, 3);
}

void BM_DilateBackward(benchmark::State& state) {
  const lol::Shape& s = kShapes[state.range(0)];
  const auto& x = frames(static_cast<int>(state.range(0)), 0);
  const auto& seed = frames(static_cast<int>(state.range(0)), 2);
  std::vector<float> grad(x.size());
  const auto r = static_cast<int32_t>(state.range(1));
  for (auto _ : state) {
    lol::dilate_backward(s, x.data(), r, seed.data(), grad.data(),
                         static_cast<int32_t>(state.range(2)));
    benchmark::DoNotOptimize(grad.data());
  }
  set_counters(state, s, 3);
}

void BM_Loss(benchmark::State& state) {
  const int shape = static_cast<int>(state.range(0));
  const lol::Shape& s = kShapes[shape];
  const auto& prev = frames(shape, 0);
  const auto& pred = frames(shape, 2);
  const bool with_grad = state.range(3) != 0;
  std::vector<float> grad(prev.size());
  std::vector<int32_t> radius(static_cast<size_t>(s.batch), static_cast<int32_t>(state.range(1)));
  lol::Options o;
  o.num_threads = static_cast<int32_t>(state.range(2));
  const lol::LossInputs in = lol_bench::loss_inputs(pred, prev, radius);
  lol::LossOutputs out;
  out.grad_pred = with_grad ? grad.data() : nullptr;
  for (auto _ : state) {
    benchmark::DoNotOptimize(lol::loss(o, s, in, out));
    benchmark::ClobberMemory();
  }
  set_counters(state, s, with_grad ? 3 : 2);
}

// The loss with gradient at (32, 3, 64, 64) on new frames every call, as in training: before each
// call (untimed) the next of eight batches of sprite frames is copied into the loss's inputs, so
// that they are in cache, as a model's output and its conditioning frames are, but no branch
// predictor has seen them. BM_Loss repeats one batch, whose branches a CPU can learn.
void BM_LossNewFrames(benchmark::State& state) {
  const lol::Shape& s = kShapes[0];
  constexpr uint32_t kBatches = 8;
  std::vector<std::vector<float>> prev_batches, pred_batches;
  for (uint32_t k = 0; k < kBatches; ++k) {
    prev_batches.push_back(lol_bench::sprite_frames(s, k + 1, 0));
    pred_batches.push_back(lol_bench::sprite_frames(s, k + 1, 2));
  }
  std::vector<float> prev(prev_batches[0].size()), pred(prev.size()), grad(prev.size());
  std::vector<int32_t> radius(static_cast<size_t>(s.batch), static_cast<int32_t>(state.range(0)));
  lol::Options o;
  o.num_threads = static_cast<int32_t>(state.range(1));
  const lol::LossInputs in = lol_bench::loss_inputs(pred, prev, radius);
  lol::LossOutputs out;
  out.grad_pred = grad.data();
  uint32_t call = 0;
  for (auto _ : state) {
    state.PauseTiming();
    prev = prev_batches[call % kBatches];
    pred = pred_batches[call % kBatches];
    ++call;
    state.ResumeTiming();
    benchmark::DoNotOptimize(lol::loss(o, s, in, out));
    benchmark::ClobberMemory();
  }
  set_counters(state, s, 3);
}

void atari_and_large(benchmark::internal::Benchmark* b, bool loss) {
  for (int threads : {1, 2}) {
    for (int r : {1, 2, 4, 8}) {
      if (loss) {
        b->Args({0, r, threads, 0})->Args({0, r, threads, 1});
      } else {
        b->Args({0, r, threads});
      }
    }
    for (int shape : {1, 2}) {
      if (loss) {
        b->Args({shape, 4, threads, 0})->Args({shape, 4, threads, 1});
      } else {
        b->Args({shape, 4, threads});
      }
    }
  }
}

BENCHMARK(BM_Edges)
    ->ArgNames({"shape", "threads"})
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->UseRealTime();
BENCHMARK(BM_Dilate)
    ->ArgNames({"shape", "r", "threads"})
    ->Apply([](benchmark::internal::Benchmark* b) { atari_and_large(b, false); })
    ->UseRealTime();
BENCHMARK(BM_EdgesBackward)
    ->ArgNames({"shape", "threads"})
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->UseRealTime();
BENCHMARK(BM_DilateBackward)
    ->ArgNames({"shape", "r", "threads"})
    ->Apply([](benchmark::internal::Benchmark* b) { atari_and_large(b, false); })
    ->UseRealTime();
BENCHMARK(BM_Loss)
    ->ArgNames({"shape", "r", "threads", "grad"})
    ->Apply([](benchmark::internal::Benchmark* b) { atari_and_large(b, true); })
    ->UseRealTime();
BENCHMARK(BM_LossNewFrames)
    ->ArgNames({"r", "threads"})
    ->ArgsProduct({{1, 2, 4, 8}, {1, 2}})
    ->UseRealTime();

}  // namespace
