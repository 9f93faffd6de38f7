// What the benchmarks share: the frames they time the loss on, the dilation's plane, and the loop
// that measures the machine's streaming bound (lol_bench, lol_bench_opencv, lol_bench_pairs).
#pragma once

#include <lol/lol.hpp>

#include <cstdint>
#include <random>
#include <vector>

namespace lol_bench {

// Sprite-like frames, as DIAMOND's Atari frames are: six rectangles per sample, each of one value
// per channel, on a background of -1, plus a little noise (well under E's dead zone). `shift`
// moves the rectangles right by that many pixels: the benchmarks' pred is prev shifted by 2.
inline std::vector<float> sprite_frames(const lol::Shape& s, uint32_t seed, int64_t shift) {
  std::mt19937 rng(seed);
  const int64_t h = s.height, w = s.width;
  std::uniform_int_distribution<int64_t> pos(0, h - h / 8), size(h / 20 + 2, h / 5);
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  std::vector<float> x(static_cast<size_t>(s.batch * s.channels * h * w), -1.0f);
  for (int64_t b = 0; b < s.batch; ++b) {
    for (int k = 0; k < 6; ++k) {
      const int64_t top = pos(rng), left = pos(rng), sh = size(rng), sw = size(rng);
      for (int64_t c = 0; c < s.channels; ++c) {
        const float v = value(rng);
        for (int64_t i = top; i < top + sh && i < h; ++i) {
          for (int64_t j = left + shift; j < left + shift + sw && j < w; ++j) {
            x[static_cast<size_t>(((b * s.channels + c) * h + i) * w + j)] = v;
          }
        }
      }
    }
  }
  for (float& v : x)
    v += noise(rng);
  return x;
}

// One (n, n) plane of values drawn uniformly from [-1, 1]: the dilation's input.
inline std::vector<float> random_plane(int64_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  std::vector<float> a(static_cast<size_t>(n * n));
  for (float& v : a)
    v = value(rng);
  return a;
}

// lol's dilation of that plane, on one thread.
inline void dilate_lol(int64_t n, const float* a, int32_t r, float* out) {
  lol::dilate({1, 1, n, n, lol::Layout::nchw}, a, r, out, /*num_threads=*/1);
}

// The loss's inputs as the benchmarks time it: pred and prev, one radius per sample, no mask or
// sigma.
inline lol::LossInputs loss_inputs(const std::vector<float>& pred, const std::vector<float>& prev,
                                   const std::vector<int32_t>& radius) {
  lol::LossInputs in;
  in.pred = pred.data();
  in.prev = prev.data();
  in.radius = radius.data();
  return in;
}

// The streaming bound: c = a + b, what any pass that reads two arrays and writes a third costs at
// the least.
inline void stream_add(const float* a, const float* b, int64_t count, float* c) {
  for (int64_t i = 0; i < count; ++i)
    c[i] = a[i] + b[i];
}

}  // namespace lol_bench
