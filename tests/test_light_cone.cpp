// lol::light_cone_radius against a brute-force reference (the smallest r whose dilation of
// supp E(prev) contains supp E(next)), on thousands of random sprite transitions, with and without
// a mask, quantile < 1, symmetric; exact displacements of moving sprites; RadiusHistogram.
#include <gtest/gtest.h>

#include <lol/edges.hpp>
#include <lol/error.hpp>
#include <lol/light_cone.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>

#include "reference.hpp"

namespace {

// Brute force on supports: dilate with growing r until enough target pixels are covered.
int32_t brute_force_radius(const std::vector<uint8_t>& source, const std::vector<uint8_t>& target,
                           const std::vector<float>* mask, float threshold, int64_t h, int64_t w,
                           double q, int32_t cap) {
  const int64_t n = h * w;
  int64_t total = 0;
  for (int64_t p = 0; p < n; ++p)
    total += target[p] && (!mask || (*mask)[p] >= threshold);
  if (total == 0) return 0;
  const double exact = q * static_cast<double>(total);
  const int64_t needed =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil(exact - 1e-6 * exact)));
  std::vector<double> src(source.begin(), source.end()), dilated(n);
  for (int32_t r = 0; r < cap; ++r) {
    ref::dilate_plane(src.data(), h, w, r, dilated.data(), nullptr);
    int64_t covered = 0;
    for (int64_t p = 0; p < n; ++p) {
      covered += target[p] && (!mask || (*mask)[p] >= threshold) && dilated[p] > 0.0;
    }
    if (covered >= needed) return r;
  }
  return cap;
}

std::vector<uint8_t> support(const std::vector<float>& e, int64_t offset, int64_t n) {
  std::vector<uint8_t> s(n);
  for (int64_t p = 0; p < n; ++p)
    s[p] = e[offset + p] > 0.0f;
  return s;
}

struct Transitions {
  int64_t b, c, h, w;
  std::vector<float> prev, next;
};

// Random sprite transitions: sprites move by up to `max_shift`, some appear or vanish, a few
// frames are empty (flat), with a little noise.
Transitions random_transitions(std::mt19937& rng, int64_t b, int64_t c, int64_t h, int64_t w,
                               int max_shift) {
  Transitions t{b, c, h, w, {}, {}};
  std::vector<double> prev(b * c * h * w), next(prev.size());
  std::uniform_int_distribution<int> shift(-max_shift, max_shift), coin(0, 9), count(0, 4);
  for (int64_t s = 0; s < b; ++s) {
    auto sprites = ref::random_sprites(rng, count(rng), c, h, w);
    ref::draw_sprites(sprites, c, h, w, 0, 0, 0.0, 0.005, rng, prev.data() + s * c * h * w);
    if (coin(rng) == 0) sprites.clear();                                             // all vanish
    if (coin(rng) == 0) sprites.push_back(ref::random_sprites(rng, 1, c, h, w)[0]);  // a spawn
    const int dy = shift(rng), dx = shift(rng);
    ref::draw_sprites(sprites, c, h, w, dy, dx, 0.0, 0.005, rng, next.data() + s * c * h * w);
  }
  t.prev = ref::to_float(prev);
  t.next = ref::to_float(next);
  return t;
}

struct RadiusCase {
  bool masked;
  float quantile;
  bool symmetric;
  int32_t max_radius;
};

class RadiusVsBruteForce : public ::testing::TestWithParam<RadiusCase> {};

TEST_P(RadiusVsBruteForce, ThousandsOfRandomTransitions) {
  const RadiusCase k = GetParam();
  std::mt19937 rng(1234);
  int64_t checked = 0, nonzero = 0;
  std::set<int32_t> seen;
  for (int round = 0; round < 25; ++round) {
    const int64_t h = 12 + round % 7, w = 13 + (round * 3) % 11;
    const Transitions t = random_transitions(rng, 40, 2, h, w, 4);
    const int64_t n = h * w;
    std::vector<float> mask(n);
    std::uniform_real_distribution<float> m(0.0f, 1.0f);
    for (float& v : mask)
      v = m(rng);
    lol::RadiusOptions ro;
    ro.quantile = k.quantile;
    ro.symmetric = k.symmetric;
    ro.max_radius = k.max_radius;
    const lol::Shape shape{t.b, t.c, h, w, lol::Layout::nchw};
    std::vector<int32_t> radius(t.b, -5);
    lol::light_cone_radius({}, ro, shape, t.prev.data(), t.next.data(),
                           k.masked ? mask.data() : nullptr, radius.data());
    std::vector<float> e_prev(t.prev.size()), e_next(t.next.size());
    lol::edges({}, shape, t.prev.data(), e_prev.data());
    lol::edges({}, shape, t.next.data(), e_next.data());
    const int32_t cap = k.max_radius >= 0 ? k.max_radius : static_cast<int32_t>(std::max(h, w));
    for (int64_t s = 0; s < t.b; ++s) {
      int32_t expect = 0;
      for (int64_t c = 0; c < t.c; ++c) {
        const int64_t off = (s * t.c + c) * n;
        const auto sp = support(e_prev, off, n), sn = support(e_next, off, n);
        const auto* mp = k.masked ? &mask : nullptr;
        expect = std::max(expect, brute_force_radius(sp, sn, mp, 0.5f, h, w, k.quantile, cap));
        if (k.symmetric) {
          expect = std::max(expect, brute_force_radius(sn, sp, mp, 0.5f, h, w, k.quantile, cap));
        }
      }
      ASSERT_EQ(radius[s], expect) << "round " << round << " sample " << s;
      ++checked;
      nonzero += expect > 0;
      seen.insert(expect);
    }
  }
  EXPECT_EQ(checked, 1000);
  EXPECT_GT(nonzero, 500) << "most transitions move something";
  EXPECT_GE(seen.size(), 4u) << "the transitions should exercise many radii";
}

INSTANTIATE_TEST_SUITE_P(Options, RadiusVsBruteForce,
                         ::testing::Values(RadiusCase{false, 1.0f, false, -1},
                                           RadiusCase{true, 1.0f, false, -1},
                                           RadiusCase{false, 0.8f, false, -1},
                                           RadiusCase{true, 0.5f, true, -1},
                                           RadiusCase{false, 1.0f, true, 3}));

// The distance transform (a per-target kernel: run by every LOL_SIMD target of the suite) on
// rows and columns of one pixel, widths on both sides of every vector width, empty, sparse and
// dense supports and small and large caps. The quantiles at the target pixels' ranks recover
// their whole sorted list of distances, which must be the brute-force one: for each target pixel,
// the chessboard distance to the nearest source pixel, capped. On small planes a mask that keeps
// one pixel reads every target pixel's distance alone.
TEST(LightCone, DistanceTransformAtEveryRankOnOddSizes) {
  std::mt19937 rng(77);
  const std::pair<int64_t, int64_t> sizes[] = {
      {1, 1},   {1, 2},  {1, 7},   {1, 33},  {1, 70},  {2, 1},  {7, 1},   {33, 1},
      {2, 2},   {3, 15}, {5, 16},  {4, 17},  {9, 31},  {6, 32}, {11, 33}, {17, 8},
      {16, 48}, {7, 49}, {13, 64}, {10, 65}, {21, 79}, {32, 40}};
  int64_t checked = 0;
  std::set<int32_t> seen;
  for (const auto& size : sizes) {
    const int64_t h = size.first, w = size.second;  // not a structured binding: lambdas use them
    const int64_t n = h * w;
    // Frames: dots on a dark ground at a density, or, for a negative density, -density random
    // sprites. Random contrasts: strong ones give thick edges, faint ones thin, broken supports
    // with isolated pixels near the dead zone.
    auto frame = [&](double density) {
      std::vector<float> x(n, -1.0f);
      std::uniform_real_distribution<float> value(-1.0f, 1.0f);
      if (density >= 0.0) {
        std::bernoulli_distribution dot(density);
        for (float& v : x)
          if (dot(rng)) v = value(rng);
        return x;
      }
      // The sprites of the test above, on a grey ground, with a little noise.
      std::vector<double> planes(n);
      const auto sprites = ref::random_sprites(rng, static_cast<int64_t>(-density), 1, h, w);
      ref::draw_sprites(sprites, 1, h, w, 0, 0, 0.0, 0.005, rng, planes.data());
      return ref::to_float(planes);
    };
    for (double source_density : {0.0, 0.01, 0.05, 0.3, -1.0, -3.0}) {
      for (double target_density : {0.02, 0.5, -2.0, -6.0}) {
        const std::vector<float> prev = frame(source_density), next = frame(target_density);
        const lol::Shape shape{1, 1, h, w, lol::Layout::nchw};
        std::vector<float> e_prev(n), e_next(n);
        lol::edges({}, shape, prev.data(), e_prev.data());
        lol::edges({}, shape, next.data(), e_next.data());
        std::vector<int64_t> exact;  // every target pixel's distance, INT64_MAX for no source
        std::vector<float> one_pixel(n, 0.0f);
        for (int64_t p = 0; p < n; ++p) {
          if (!(e_next[p] > 0.0f)) continue;
          int64_t best = INT64_MAX;
          for (int64_t s = 0; s < n; ++s) {
            if (!(e_prev[s] > 0.0f)) continue;
            best = std::min(best, std::max(std::abs(p / w - s / w), std::abs(p % w - s % w)));
          }
          exact.push_back(best);
          if (n <= 300) {
            // Small planes: this pixel's distance alone, through a mask that keeps only it.
            one_pixel[p] = 1.0f;
            int32_t r = -1;
            lol::light_cone_radius({}, {}, shape, prev.data(), next.data(), one_pixel.data(), &r);
            one_pixel[p] = 0.0f;
            ASSERT_EQ(r, std::min<int64_t>(best, std::max(h, w))) << h << "x" << w << " at " << p;
            ++checked;
          }
        }
        std::sort(exact.begin(), exact.end());
        for (int32_t max_radius : {-1, 0, 1, 3, 1000}) {
          const int64_t cap = max_radius >= 0 ? max_radius : std::max(h, w);
          std::vector<int32_t> expect;
          for (int64_t d : exact)
            expect.push_back(static_cast<int32_t>(std::min(d, cap)));
          lol::RadiusOptions ro;
          ro.max_radius = max_radius;
          int32_t r = -1;
          lol::light_cone_radius({}, ro, shape, prev.data(), next.data(), nullptr, &r);
          ASSERT_EQ(r, expect.empty() ? 0 : expect.back()) << h << "x" << w << " cap " << cap;
          // Both ends of every run of equal distances (the list is sorted: that pins all of it).
          const auto total = static_cast<int64_t>(expect.size());
          for (int64_t k = 1; k <= total; ++k) {
            const bool first = k == 1 || expect[k - 2] != expect[k - 1];
            const bool last = k == total || expect[k] != expect[k - 1];
            if (!first && !last) continue;
            ro.quantile = static_cast<float>((static_cast<double>(k) - 0.5) / total);
            lol::light_cone_radius({}, ro, shape, prev.data(), next.data(), nullptr, &r);
            ASSERT_EQ(r, expect[k - 1]) << h << "x" << w << " cap " << cap << " rank " << k;
            ++checked;
            seen.insert(r);
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 2000);
  EXPECT_GE(seen.size(), 20u) << "many distances, the caps among them";
}

// check_finite's scan of the frames (a per-target kernel): one NaN, Inf or -Inf, or a finite
// float beyond +-2^124 (where E's sums overflow), at every position of planes whose sizes
// straddle every vector width; +-2^124 itself must pass.
TEST(LightCone, CheckFiniteFindsEveryBadFrameValueAtEveryPosition) {
  const float limit = 0x1p124f;
  const struct {
    float value;
    lol::Status status;
  } bad[] = {{std::numeric_limits<float>::quiet_NaN(), lol::Status::nonfinite},
             {std::numeric_limits<float>::infinity(), lol::Status::nonfinite},
             {-std::numeric_limits<float>::infinity(), lol::Status::nonfinite},
             {std::nextafter(limit, 2 * limit), lol::Status::invalid_argument},
             {-std::numeric_limits<float>::max(), lol::Status::invalid_argument}};
  for (int64_t w : {1, 3, 4, 7, 8, 15, 16, 17, 31, 33}) {
    const int64_t n = 2 * w;  // one sample, one channel, two rows
    const lol::Shape shape{1, 1, 2, w, lol::Layout::nchw};
    for (int64_t k = 0; k < n; ++k) {
      std::vector<float> prev(n, 0.25f), next(n, 0.25f);
      int32_t r = -1;
      prev[k] = limit;
      next[n - 1 - k] = -limit;
      lol::light_cone_radius({}, {}, shape, prev.data(), next.data(), nullptr, &r);
      for (const auto& b : bad) {
        prev[k] = b.value;
        try {
          lol::light_cone_radius({}, {}, shape, prev.data(), next.data(), nullptr, &r);
          ADD_FAILURE() << "w " << w << " k " << k << ": no error";
        } catch (const lol::Error& e) {
          EXPECT_EQ(e.status(), b.status) << e.what();
          EXPECT_NE(std::string(e.what()).find("prev[" + std::to_string(k) + "]"),
                    std::string::npos)
              << e.what();
        }
        prev[k] = 0.25f;
        next[k] = b.value;
        EXPECT_THROW(lol::light_cone_radius({}, {}, shape, prev.data(), next.data(), nullptr, &r),
                     lol::Error);
        next[k] = 0.25f;
      }
    }
  }
}

// The same on frames long enough for the scan's prefetching loop (2048 floats ahead, src/kernels/
// finite_kernels.inl): a bad value at the start, on either side of where that loop hands over to
// the plain one, and at the end, on one thread and on two (whose halves each hand over).
TEST(LightCone, CheckFiniteFindsBadValuesAcrossTheScansPrefetchingLoop) {
  for (int64_t n : {int64_t{2049}, int64_t{2100}, int64_t{4111}, int64_t{9000}}) {
    const lol::Shape shape{1, 1, 1, n, lol::Layout::nchw};
    std::vector<int64_t> positions;
    for (int64_t k = 0; k < 40; ++k) {
      for (int64_t at : {k, n - 1 - k, n - 2048 - 20 + k, n / 2 - 2048 - 20 + k, n / 2 + k}) {
        if (at >= 0 && at < n) positions.push_back(at);
      }
    }
    for (int32_t threads : {1, 2}) {
      lol::Options options;
      options.num_threads = threads;
      std::vector<float> prev(static_cast<size_t>(n), 0.25f), next = prev;
      int32_t r = -1;
      for (int64_t k : positions) {
        for (float bad : {std::numeric_limits<float>::quiet_NaN(), 0x1p125f}) {
          prev[static_cast<size_t>(k)] = bad;
          try {
            lol::light_cone_radius(options, {}, shape, prev.data(), next.data(), nullptr, &r);
            ADD_FAILURE() << "n " << n << " k " << k << ": no error";
          } catch (const lol::Error& e) {
            EXPECT_NE(std::string(e.what()).find("prev[" + std::to_string(k) + "]"),
                      std::string::npos)
                << e.what();
          }
          prev[static_cast<size_t>(k)] = 0.25f;
        }
      }
    }
  }
}

// Full-contrast sprites moved by exactly d pixels (Chebyshev) give r = d, for every d.
TEST(LightCone, MovingSpritesGiveTheirDisplacement) {
  const int64_t h = 48, w = 56;
  for (int d = 0; d <= 9; ++d) {
    for (auto [dy, dx] : {std::pair{0, d}, std::pair{d, 0}, std::pair{-d, d / 2}}) {
      std::vector<double> prev(3 * h * w), next(prev.size());
      const std::vector<ref::Sprite> sprites = {{12, 12, 8, 10, {1.0, 0.2, -0.4}},
                                                {26, 30, 9, 9, {-0.5, 1.0, 0.6}}};
      std::mt19937 unused(0);
      ref::draw_sprites(sprites, 3, h, w, 0, 0, -1.0, 0.0, unused, prev.data());
      ref::draw_sprites(sprites, 3, h, w, dy, dx, -1.0, 0.0, unused, next.data());
      const auto pf = ref::to_float(prev), nf = ref::to_float(next);
      int32_t r = -1, rs = -1;
      lol::light_cone_radius({}, {}, {1, 3, h, w, lol::Layout::nchw}, pf.data(), nf.data(), nullptr,
                             &r);
      lol::RadiusOptions symmetric;
      symmetric.symmetric = true;
      lol::light_cone_radius({}, symmetric, {1, 3, h, w, lol::Layout::nchw}, pf.data(), nf.data(),
                             nullptr, &rs);
      EXPECT_EQ(r, std::max(std::abs(dy), std::abs(dx))) << dy << "," << dx;
      EXPECT_EQ(rs, r) << "a rigid move is symmetric";
    }
  }
}

TEST(LightCone, EmptySourceGivesTheCapAndEmptyTargetZero) {
  const int64_t h = 10, w = 12;
  std::vector<float> flat(h * w, 0.2f), sprite(h * w, 0.2f);
  for (int64_t i = 3; i < 6; ++i)
    for (int64_t j = 3; j < 7; ++j)
      sprite[i * w + j] = 0.9f;
  const lol::Shape shape{1, 1, h, w, lol::Layout::nchw};
  int32_t r = -1;
  lol::light_cone_radius({}, {}, shape, flat.data(), sprite.data(), nullptr, &r);
  EXPECT_EQ(r, 12) << "max(H, W)";
  lol::RadiusOptions capped;
  capped.max_radius = 5;
  lol::light_cone_radius({}, capped, shape, flat.data(), sprite.data(), nullptr, &r);
  EXPECT_EQ(r, 5);
  lol::light_cone_radius({}, {}, shape, sprite.data(), flat.data(), nullptr, &r);
  EXPECT_EQ(r, 0) << "nothing appears: nothing to explain";
  // The largest cap costs no more than max(H, W): the counts never need more bins.
  lol::RadiusOptions huge;
  huge.max_radius = INT32_MAX;
  lol::light_cone_radius({}, huge, shape, flat.data(), sprite.data(), nullptr, &r);
  EXPECT_EQ(r, INT32_MAX);
  lol::light_cone_radius({}, huge, shape, sprite.data(), sprite.data(), nullptr, &r);
  EXPECT_EQ(r, 0);
  lol::RadiusHistogram histogram;  // sparse: a radius of INT32_MAX is one bin
  histogram.add(INT32_MAX);
  histogram.add(3);
  EXPECT_EQ(histogram.quantile(1.0), INT32_MAX);
  EXPECT_EQ(histogram.quantile(0.5), 3);
  lol::RadiusOptions symmetric;
  symmetric.symmetric = true;
  lol::light_cone_radius({}, symmetric, shape, sprite.data(), flat.data(), nullptr, &r);
  EXPECT_EQ(r, 12) << "everything vanished without a successor";
}

// The effect of q: a blurred, noisy frame pair whose sprites move by 2 and where a faint edge
// crosses the dead zone far away in the next frame only. q = 1 jumps to that edge; a quantile
// ignores the few far pixels and returns the motion (plus the pixel the blur adds).
TEST(LightCone, QuantileIgnoresAFewFarEdgePixels) {
  const int64_t h = 64, w = 64;
  std::vector<double> prev(h * w), next(h * w);
  const std::vector<ref::Sprite> sprites = {{10, 10, 14, 16, {0.8}}, {36, 30, 12, 12, {-0.7}}};
  std::mt19937 rng(3);
  ref::draw_sprites(sprites, 1, h, w, 0, 0, 0.0, 0.003, rng, prev.data());
  ref::draw_sprites(sprites, 1, h, w, 2, 2, 0.0, 0.003, rng, next.data());
  // A 3x3 box blur (area-resampling-like softness) on both frames.
  auto blur = [&](std::vector<double>& x) {
    std::vector<double> y(x.size());
    for (int64_t i = 0; i < h; ++i)
      for (int64_t j = 0; j < w; ++j) {
        double s = 0.0;
        for (int di = -1; di <= 1; ++di)
          for (int dj = -1; dj <= 1; ++dj)
            s += x[ref::clamp_index(i + di, h) * w + ref::clamp_index(j + dj, w)];
        y[i * w + j] = s / 9.0;
      }
    x = y;
  };
  blur(prev);
  blur(next);
  next[60 * w + 60] += 0.35;  // a faint speck: an edge in next only, far from everything
  const auto pf = ref::to_float(prev), nf = ref::to_float(next);
  const lol::Shape shape{1, 1, h, w, lol::Layout::nchw};
  std::vector<int32_t> by_q;
  for (float q : {1.0f, 0.99f, 0.98f, 0.95f, 0.9f}) {
    lol::RadiusOptions ro;
    ro.quantile = q;
    int32_t r = -1;
    lol::light_cone_radius({}, ro, shape, pf.data(), nf.data(), nullptr, &r);
    by_q.push_back(r);
  }
  // Measured: 18, 17, 3, 2, 2. The speck's few edge pixels are 2-3 % of the frame's, so q has to
  // go below 0.98 to ignore them; docs/estimators.md recommends q = 0.95 for soft frames.
  EXPECT_GT(by_q[0], 10) << "q = 1 is pulled to the speck";
  for (size_t k = 1; k < by_q.size(); ++k)
    EXPECT_LE(by_q[k], by_q[k - 1]) << "monotone in q";
  EXPECT_GE(by_q[3], 2);
  EXPECT_LE(by_q[3], 3) << "q = 0.95: the motion, or the motion plus the blur's pixel";
}

TEST(LightCone, LayoutsAndThreadsAgree) {
  std::mt19937 rng(9);
  const Transitions t = random_transitions(rng, 9, 3, 17, 21, 3);
  const ref::Dims d{t.b, t.c, t.h, t.w};
  std::vector<int32_t> a(t.b), b(t.b), c(t.b);
  lol::Options one;
  one.num_threads = 1;
  lol::light_cone_radius(one, {}, {t.b, t.c, t.h, t.w, lol::Layout::nchw}, t.prev.data(),
                         t.next.data(), nullptr, a.data());
  lol::light_cone_radius({}, {}, {t.b, t.c, t.h, t.w, lol::Layout::nchw}, t.prev.data(),
                         t.next.data(), nullptr, b.data());
  const auto pt = ref::nchw_to_nhwc(t.prev, d), nt = ref::nchw_to_nhwc(t.next, d);
  lol::light_cone_radius({}, {}, {t.b, t.c, t.h, t.w, lol::Layout::nhwc}, pt.data(), nt.data(),
                         nullptr, c.data());
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
}

TEST(LightCone, BadOptionsThrowAndWriteNothing) {
  std::vector<float> x(16, 0.0f);
  std::vector<int32_t> r(1, 77);
  const lol::Shape shape{1, 1, 4, 4, lol::Layout::nchw};
  auto expect_invalid = [&](lol::RadiusOptions ro, const char* needle) {
    try {
      lol::light_cone_radius({}, ro, shape, x.data(), x.data(), nullptr, r.data());
      ADD_FAILURE() << "expected lol::Error for " << needle;
    } catch (const lol::Error& e) {
      EXPECT_EQ(e.status(), lol::Status::invalid_argument);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_EQ(r[0], 77);
  };
  lol::RadiusOptions ro;
  ro.quantile = 0.0f;
  expect_invalid(ro, "radius_options.quantile = 0");
  ro = {};
  ro.quantile = 1.5f;
  expect_invalid(ro, "radius_options.quantile = 1.5");
  ro = {};
  ro.mask_threshold = -0.5f;
  expect_invalid(ro, "radius_options.mask_threshold = -0.5");
  ro = {};
  ro.max_radius = -2;
  expect_invalid(ro, "radius_options.max_radius = -2");
  std::vector<float> bad_mask(16, 1.0f);
  bad_mask[3] = 2.0f;
  EXPECT_THROW(lol::light_cone_radius({}, {}, shape, x.data(), x.data(), bad_mask.data(), r.data()),
               lol::Error);
  EXPECT_EQ(r[0], 77);
}

TEST(RadiusHistogram, QuantilesMergeAndErrors) {
  lol::RadiusHistogram a, b, all;
  const std::vector<int32_t> first = {0, 1, 1, 2, 2, 2, 3}, second = {5, 2, 1, 8};
  a.add(first.data(), static_cast<int64_t>(first.size()));
  b.add(second.data(), static_cast<int64_t>(second.size()));
  all.add(second.data(), static_cast<int64_t>(second.size()));
  all.add(first.data(), static_cast<int64_t>(first.size()));
  a.merge(b);
  EXPECT_EQ(a.bins(), all.bins());
  EXPECT_EQ(a.total(), 11);
  // Sorted: 0 1 1 1 2 2 2 2 3 5 8.
  EXPECT_EQ(a.quantile(1.0), 8);
  EXPECT_EQ(a.quantile(0.9), 5);   // ceil(9.9) = 10th
  EXPECT_EQ(a.quantile(0.5), 2);   // ceil(5.5) = 6th
  EXPECT_EQ(a.quantile(1e-9), 0);  // the first
  EXPECT_EQ(lol::RadiusHistogram().quantile(0.5), 0);
  lol::RadiusHistogram ten;
  for (int32_t r = 1; r <= 10; ++r)
    ten.add(r);
  EXPECT_EQ(ten.quantile(0.3f), 3) << "0.3f * 10 is the 3rd, whatever 0.3f's rounding";
  EXPECT_THROW(a.add(-1), lol::Error);
  EXPECT_THROW(a.quantile(0.0), lol::Error);
  EXPECT_THROW(a.quantile(1.01), lol::Error);
  const std::vector<int32_t> with_negative = {1, -3};
  EXPECT_THROW(a.add(with_negative.data(), 2), lol::Error);
  EXPECT_EQ(a.total(), 11) << "a rejected batch adds nothing";
}

// The rank ceil(q n) forgives q's float rounding by less than a rank, whatever n. (A forgiveness
// of 1e-6 q n was a whole rank from n = 10^6 on: q = 1 then missed the largest radius; the
// fuzzer found it at n = 1 239 296.)
TEST(RadiusHistogram, QuantileRanksHoldForLargeTotals) {
  lol::RadiusHistogram h;
  h.add_repeated(2, 1'239'295);
  h.add(9);
  EXPECT_EQ(h.quantile(1.0), 9) << "q = 1 is the largest whatever the total";
  EXPECT_EQ(h.quantile(1.0f), 9);
  lol::RadiusHistogram big;  // 4e9 + 1 radii: the 3e9 + 1st is the first 5
  big.add_repeated(1, 3'000'000'000);
  big.add_repeated(5, 1'000'000'000);
  big.add(7);
  EXPECT_EQ(big.quantile(1.0), 7);
  EXPECT_EQ(big.quantile(0.75), 5) << "ceil(0.75 (4e9 + 1)) = 3e9 + 1";
  EXPECT_EQ(big.quantile(0.5), 1);
}

}  // namespace
