// lol against OpenCV 4.6, side by side in one run, both on one thread:
//   BM_Dilate_lol/N/r, BM_Dilate_opencv/N/r: grey-scale dilation of one float32 (N, N) plane with
//     a (2r + 1)^2 square; cv::dilate with its default border ("the maximum is not affected by the
//     border"), which is lol's clipped window.
//   BM_Radius_lol/S, BM_Radius_opencv/S: the exact light-cone radius of one (1, 3, S, S)
//     transition; lol::light_cone_radius against lol::edges for both frames (the same E) followed,
//     per channel, by cv::distanceTransform(DIST_C) of the complement of supp E(prev) and the
//     maximum over supp E(next).
//   BM_Stream: c = a + b over three 1.57 MB float arrays (a (32, 3, 64, 64) tensor each), the
//     machine's streaming bound.
// Every pair is checked for exactly equal results before it is timed; a mismatch aborts the run.
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <lol/lol.hpp>

#include "bench_data.hpp"
#include "opencv_dilate.hpp"

namespace {

[[noreturn]] void fail(const std::string& message) {
  std::fprintf(stderr, "bench_opencv: %s\n", message.c_str());
  std::abort();
}

// A counter that reads in ns per `units`: the inverse of a rate of units * 1e-9 per second. (The
// console shows it with an "s" appended, its unit for any inverted rate.)
benchmark::Counter ns_per(double units) {
  return benchmark::Counter(
      units * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// ---------------------------------------------------------------------------------------------
// Dilation of one plane (the calls and their check: opencv_dilate.hpp).

using lol_bench::check_dilate;
using lol_bench::dilate_lol;
using lol_bench::dilate_opencv;
using lol_bench::random_plane;
using lol_bench::square;

void dilate_counters(benchmark::State& state, int64_t n) {
  state.SetBytesProcessed(state.iterations() * 2 * n * n * static_cast<int64_t>(sizeof(float)));
  state.counters["ns_per_pixel"] = ns_per(static_cast<double>(n * n));
}

void bm_dilate_lol(benchmark::State& state, int64_t n, int32_t r) {
  check_dilate(n, r);
  const auto a = random_plane(n, 2);
  std::vector<float> out(a.size());
  for (auto _ : state) {
    dilate_lol(n, a.data(), r, out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  dilate_counters(state, n);
}

void bm_dilate_opencv(benchmark::State& state, int64_t n, int32_t r) {
  check_dilate(n, r);
  cv::setNumThreads(1);
  auto a = random_plane(n, 2);
  std::vector<float> out(a.size());
  const cv::Mat src(static_cast<int>(n), static_cast<int>(n), CV_32F, a.data());
  cv::Mat dst(static_cast<int>(n), static_cast<int>(n), CV_32F, out.data());
  const cv::Mat kernel = square(r);
  for (auto _ : state) {
    dilate_opencv(src, kernel, dst);
    benchmark::DoNotOptimize(dst.data);
    benchmark::ClobberMemory();
  }
  dilate_counters(state, n);
}

// ---------------------------------------------------------------------------------------------
// The light-cone radius of one transition.

constexpr int64_t kChannels = 3;

// Sprite-like (1, 3, s, s) frames: a few rectangles on a background plus a little noise; `shift`
// moves every rectangle right.
std::vector<float> frames(int64_t s, uint32_t seed, int64_t shift) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int64_t> pos(0, s - s / 8), size(3, s / 5);
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  std::vector<float> x(static_cast<size_t>(kChannels * s * s), -1.0f);
  for (int sprite = 0; sprite < 6; ++sprite) {
    const int64_t top = pos(rng), left = pos(rng), h = size(rng), w = size(rng);
    for (int64_t c = 0; c < kChannels; ++c) {
      const float v = value(rng);
      for (int64_t i = top; i < top + h && i < s; ++i)
        for (int64_t j = left + shift; j < left + shift + w && j < s; ++j)
          x[static_cast<size_t>((c * s + i) * s + j)] = v;
    }
  }
  for (float& v : x)
    v += noise(rng);
  return x;
}

lol::Options edge_options() {
  lol::Options o;
  o.num_threads = 1;
  return o;
}

const lol::RadiusOptions kRadiusOptions{1.0f, 0.5f, false, 100000};

struct Transition {
  int64_t s = 0;
  lol::Shape shape;
  std::vector<float> prev, next;
  std::vector<float> e_prev, e_next;  // the OpenCV path's buffers
  cv::Mat source, target, distance;   // (s, s): CV_8U, CV_8U, CV_32F
};

bool empty_support_in_a_channel(const std::vector<float>& e, int64_t n) {
  for (int64_t c = 0; c < kChannels; ++c) {
    bool any = false;
    for (int64_t p = c * n; p < (c + 1) * n && !any; ++p)
      any = e[static_cast<size_t>(p)] > 0.0f;
    if (!any) return true;
  }
  return false;
}

// prev -> next shifted by 2 pixels. A seed whose supp E(prev) is empty in some channel is skipped:
// there lol's radius is the cap and OpenCV's transform has no zero pixel to measure from.
Transition transition(int64_t s) {
  Transition t;
  t.s = s;
  t.shape = {1, kChannels, s, s, lol::Layout::nchw};
  t.e_prev.resize(static_cast<size_t>(kChannels * s * s));
  t.e_next.resize(t.e_prev.size());
  for (uint32_t seed = 1;; ++seed) {
    if (seed > 100) fail("no seed in 1..100 gives a non-empty supp E(prev) in every channel");
    t.prev = frames(s, seed, 0);
    t.next = frames(s, seed, 2);
    lol::edges(edge_options(), t.shape, t.prev.data(), t.e_prev.data());
    if (!empty_support_in_a_channel(t.e_prev, s * s)) break;
  }
  const int side = static_cast<int>(s);
  t.source.create(side, side, CV_8U);
  t.target.create(side, side, CV_8U);
  t.distance.create(side, side, CV_32F);
  return t;
}

int32_t radius_lol(const Transition& t) {
  int32_t r = -1;
  lol::light_cone_radius(edge_options(), kRadiusOptions, t.shape, t.prev.data(), t.next.data(),
                         nullptr, &r);
  return r;
}

// The same quantity through OpenCV: distanceTransform gives every pixel's chessboard distance to
// the nearest zero pixel, so the source is 0 on supp E(prev) and 255 elsewhere.
int32_t radius_opencv(Transition& t) {
  const lol::Options o = edge_options();
  lol::edges(o, t.shape, t.prev.data(), t.e_prev.data());
  lol::edges(o, t.shape, t.next.data(), t.e_next.data());
  const int side = static_cast<int>(t.s);
  double r = 0.0;
  for (int64_t c = 0; c < kChannels; ++c) {
    const size_t offset = static_cast<size_t>(c * t.s * t.s);
    const cv::Mat e_prev(side, side, CV_32F, t.e_prev.data() + offset);
    const cv::Mat e_next(side, side, CV_32F, t.e_next.data() + offset);
    cv::compare(e_prev, 0.0, t.source, cv::CMP_LE);
    cv::distanceTransform(t.source, t.distance, cv::DIST_C, 3, CV_32F);
    cv::compare(e_next, 0.0, t.target, cv::CMP_GT);
    double m = 0.0;  // 0 when supp E(next) is empty, as lol
    cv::minMaxLoc(t.distance, nullptr, &m, nullptr, nullptr, t.target);
    r = m > r ? m : r;
  }
  return static_cast<int32_t>(r);
}

int32_t check_radius(Transition& t) {
  cv::setNumThreads(1);
  const int32_t want = radius_lol(t), got = radius_opencv(t);
  if (got != want) {
    fail("light-cone radius S=" + std::to_string(t.s) + ": OpenCV gives " + std::to_string(got) +
         ", lol " + std::to_string(want));
  }
  return want;
}

void radius_counters(benchmark::State& state, const Transition& t, int32_t r) {
  const int64_t count = kChannels * t.s * t.s;
  state.SetBytesProcessed(state.iterations() * 2 * count * static_cast<int64_t>(sizeof(float)));
  state.counters["ns_per_pixel"] = ns_per(static_cast<double>(count));
  state.SetLabel("radius " + std::to_string(r));
}

void bm_radius_lol(benchmark::State& state, int64_t s) {
  auto t = transition(s);
  const int32_t r = check_radius(t);
  for (auto _ : state)
    benchmark::DoNotOptimize(radius_lol(t));
  radius_counters(state, t, r);
}

void bm_radius_opencv(benchmark::State& state, int64_t s) {
  auto t = transition(s);
  const int32_t r = check_radius(t);
  for (auto _ : state)
    benchmark::DoNotOptimize(radius_opencv(t));
  radius_counters(state, t, r);
}

// ---------------------------------------------------------------------------------------------
// The streaming bound.

void bm_stream(benchmark::State& state) {
  constexpr int64_t kCount = 32 * 3 * 64 * 64;  // 1.57 MB of floats per array
  std::vector<float> a(kCount, 1.0f), b(kCount, 2.0f), c(kCount);
  const float* pa = a.data();
  const float* pb = b.data();
  float* pc = c.data();
  for (auto _ : state) {
    lol_bench::stream_add(pa, pb, kCount, pc);
    benchmark::DoNotOptimize(pc);
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(state.iterations() * 3 * kCount * static_cast<int64_t>(sizeof(float)));
  state.counters["ns_per_element"] = ns_per(static_cast<double>(kCount));
}

// lol and OpenCV registered in pairs, so each comparison prints on adjacent lines.
bool register_benchmarks() {
  for (const int64_t n : {64, 256, 1024}) {
    for (const int32_t r : {1, 2, 4, 8, 16, 32}) {
      const std::string args = "/" + std::to_string(n) + "/" + std::to_string(r);
      benchmark::RegisterBenchmark(("BM_Dilate_lol" + args).c_str(),
                                   [n, r](benchmark::State& state) { bm_dilate_lol(state, n, r); });
      benchmark::RegisterBenchmark(
          ("BM_Dilate_opencv" + args).c_str(),
          [n, r](benchmark::State& state) { bm_dilate_opencv(state, n, r); });
    }
  }
  for (const int64_t s : {64, 256}) {
    const std::string args = "/" + std::to_string(s);
    benchmark::RegisterBenchmark(("BM_Radius_lol" + args).c_str(),
                                 [s](benchmark::State& state) { bm_radius_lol(state, s); });
    benchmark::RegisterBenchmark(("BM_Radius_opencv" + args).c_str(),
                                 [s](benchmark::State& state) { bm_radius_opencv(state, s); });
  }
  benchmark::RegisterBenchmark("BM_Stream", bm_stream);
  return true;
}

[[maybe_unused]] const bool kRegistered = register_benchmarks();

}  // namespace
