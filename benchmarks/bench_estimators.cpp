// The light-cone radius of one transition: lol's exact distance-transform path against the
// search a user would write first (dilate supp E(prev) with r = 0, 1, 2, ... until it contains
// supp E(next)), both on the same edge maps, at (1, 3, 64, 64) and (1, 3, 256, 256), for sprites
// moved by 2 and by 8 pixels.
#include <benchmark/benchmark.h>

#include <lol/lol.hpp>

#include <random>
#include <vector>

namespace {

struct Pair {
  int64_t h, w;
  std::vector<float> prev, next;
};

Pair sprites(int64_t size, int shift) {
  Pair p{size, size, std::vector<float>(3 * size * size, -1.0f), {}};
  p.next = p.prev;
  std::mt19937 rng(4);
  std::uniform_int_distribution<int64_t> pos(0, size - size / 6 - 1), extent(size / 16, size / 6);
  std::uniform_real_distribution<float> color(-0.5f, 1.0f);
  for (int s = 0; s < 8; ++s) {
    const int64_t top = pos(rng), left = pos(rng), h = extent(rng), w = extent(rng);
    for (int64_t c = 0; c < 3; ++c) {
      const float v = color(rng);
      for (int64_t i = top; i < top + h; ++i) {
        for (int64_t j = left; j < left + w; ++j) {
          p.prev[(c * size + i) * size + j] = v;
          if (j + shift < size) p.next[(c * size + i) * size + j + shift] = v;
        }
      }
    }
  }
  return p;
}

void BM_RadiusExact(benchmark::State& state) {
  const Pair p = sprites(state.range(0), static_cast<int>(state.range(1)));
  lol::Options o;
  o.num_threads = 1;
  int32_t r = -1;
  for (auto _ : state) {
    lol::light_cone_radius(o, {}, {1, 3, p.h, p.w, lol::Layout::nchw}, p.prev.data(), p.next.data(),
                           nullptr, &r);
    benchmark::DoNotOptimize(r);
  }
  state.counters["radius"] = r;
  state.SetItemsProcessed(state.iterations());
}

// The search over r with the library's own edges and dilation (a fair, fast search).
void BM_RadiusSearchByDilation(benchmark::State& state) {
  const Pair p = sprites(state.range(0), static_cast<int>(state.range(1)));
  const int64_t n = 3 * p.h * p.w;
  const lol::Shape shape{1, 3, p.h, p.w, lol::Layout::nchw};
  lol::Options o;
  o.num_threads = 1;
  std::vector<float> e_prev(n), e_next(n), source(n), dilated(n);
  int32_t r = -1;
  for (auto _ : state) {
    lol::edges(o, shape, p.prev.data(), e_prev.data());
    lol::edges(o, shape, p.next.data(), e_next.data());
    for (int64_t k = 0; k < n; ++k)
      source[k] = e_prev[k] > 0.0f ? 1.0f : 0.0f;
    const int32_t cap = static_cast<int32_t>(p.h);
    for (r = 0; r < cap; ++r) {
      lol::dilate(shape, source.data(), r, dilated.data(), 1);
      bool inside = true;
      for (int64_t k = 0; k < n && inside; ++k)
        inside = !(e_next[k] > 0.0f) || dilated[k] > 0.0f;
      if (inside) break;
    }
    benchmark::DoNotOptimize(r);
  }
  state.counters["radius"] = r;
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BM_RadiusExact)->ArgNames({"size", "shift"})->ArgsProduct({{64, 256}, {2, 8}});
BENCHMARK(BM_RadiusSearchByDilation)->ArgNames({"size", "shift"})->ArgsProduct({{64, 256}, {2, 8}});

}  // namespace
