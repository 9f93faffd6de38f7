// lol::edges and lol::edges_backward against the double-precision reference (tests/reference.hpp)
// and against central finite differences, on odd sizes, both operators, both layouts.
#include <gtest/gtest.h>

#include <lol/edges.hpp>
#include <lol/error.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "reference.hpp"

namespace {

struct EdgeCase {
  int64_t b, c, h, w;
  bool central;
  float threshold;
  float lo, hi;
};

lol::Options options_for(const EdgeCase& k) {
  lol::Options o;
  o.gradient_operator = k.central ? lol::GradientOperator::central : lol::GradientOperator::sobel;
  o.edge_threshold = k.threshold;
  o.value_lo = k.lo;
  o.value_hi = k.hi;
  return o;
}

ref::Params params_for(const EdgeCase& k) {
  ref::Params p;
  p.central = k.central;
  p.threshold = k.threshold;
  p.lo = k.lo;
  p.hi = k.hi;
  return p;
}

// Sprites in [lo, hi] plus a little noise: flat regions, ramps and saturated edges all occur.
std::vector<float> sprite_batch(const EdgeCase& k, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<double> x(static_cast<size_t>(k.b * k.c * k.h * k.w));
  for (int64_t b = 0; b < k.b; ++b) {
    const auto sprites = ref::random_sprites(rng, 4, k.c, k.h, k.w);
    ref::draw_sprites(sprites, k.c, k.h, k.w, 0, 0, 0.0, 0.02, rng, x.data() + b * k.c * k.h * k.w);
  }
  const double mid = 0.5 * (k.lo + k.hi), half = 0.5 * (k.hi - k.lo);
  for (double& v : x)
    v = mid + half * v;  // sprites are in [-0.8, 0.8]: map [-1, 1] to [lo, hi]
  return ref::to_float(x);
}

class EdgesVsReference : public ::testing::TestWithParam<EdgeCase> {};

TEST_P(EdgesVsReference, ForwardMatches) {
  const EdgeCase k = GetParam();
  const ref::Dims d{k.b, k.c, k.h, k.w};
  const auto x = sprite_batch(k, 11);
  std::vector<float> e(x.size(), -7.0f);
  lol::edges(options_for(k), {k.b, k.c, k.h, k.w, lol::Layout::nchw}, x.data(), e.data());
  const auto xd = ref::to_double(x);
  for (int64_t plane = 0; plane < k.b * k.c; ++plane) {
    const auto expect = ref::edges_plane(params_for(k), xd.data() + plane * d.plane(), k.h, k.w);
    for (int64_t q = 0; q < d.plane(); ++q) {
      ASSERT_NEAR(e[plane * d.plane() + q], expect.e[q], 2e-6)
          << "plane " << plane << " pixel " << q << " u = " << expect.u[q];
      if (expect.e[q] == 0.0) {
        ASSERT_EQ(e[plane * d.plane() + q], 0.0f) << "dead zone is exact";
      }
    }
  }
}

// Values drawn uniformly from [lo, hi]: most pixels on E's ramp, the border columns and rows
// included (the sprites seldom reach them), so that the backward's folds at the borders count.
std::vector<float> noise_batch(const EdgeCase& k, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(k.lo, k.hi);
  std::vector<float> x(static_cast<size_t>(k.b * k.c * k.h * k.w));
  for (float& v : x)
    v = value(rng);
  return x;
}

void ExpectBackwardMatchesReferenceAdjoint(const EdgeCase& k, const std::vector<float>& x) {
  const ref::Dims d{k.b, k.c, k.h, k.w};
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::vector<float> g(x.size());
  for (float& v : g)
    v = uniform(rng);
  std::vector<float> grad(x.size());
  lol::edges_backward(options_for(k), {k.b, k.c, k.h, k.w, lol::Layout::nchw}, x.data(), g.data(),
                      grad.data());
  const auto xd = ref::to_double(x), gd = ref::to_double(g);
  std::vector<double> expect(x.size(), 0.0);
  double scale = 0.0;
  for (int64_t plane = 0; plane < k.b * k.c; ++plane) {
    const auto ep = ref::edges_plane(params_for(k), xd.data() + plane * d.plane(), k.h, k.w);
    ref::edges_backward_plane(params_for(k), ep, gd.data() + plane * d.plane(), k.h, k.w,
                              expect.data() + plane * d.plane());
  }
  for (double v : expect)
    scale = std::max(scale, std::fabs(v));
  for (size_t q = 0; q < x.size(); ++q) {
    ASSERT_NEAR(grad[q], expect[q], 1e-5 * (scale + 1e-3)) << "element " << q;
  }
}

TEST_P(EdgesVsReference, BackwardMatchesReferenceAdjoint) {
  ExpectBackwardMatchesReferenceAdjoint(GetParam(), sprite_batch(GetParam(), 12));
}

TEST_P(EdgesVsReference, BackwardMatchesReferenceAdjointOnNoise) {
  ExpectBackwardMatchesReferenceAdjoint(GetParam(), noise_batch(GetParam(), 13));
}

TEST(Edges, BackwardOnTheTiniestRampsMatchesReferenceAdjoint) {
  // With no dead zone every nonzero gradient is on E's ramp, however small: noise of amplitude
  // 1e-18 gives norms near 1e-18, whose backward factors ramp_scale / norm are near 1e17. The
  // kernels divide by max(norm, FLT_MIN), which must leave such norms alone.
  for (bool central : {false, true}) {
    const EdgeCase k{1, 2, 7, 37, central, 0.0f, -1, 1};
    auto x = noise_batch(k, 14);
    for (float& v : x)
      v *= 1e-18f;
    ExpectBackwardMatchesReferenceAdjoint(k, x);
  }
}

TEST_P(EdgesVsReference, LayoutsAgreeBitwise) {
  const EdgeCase k = GetParam();
  const ref::Dims d{k.b, k.c, k.h, k.w};
  const auto x = sprite_batch(k, 13);
  std::vector<float> g(x.size());
  for (size_t q = 0; q < g.size(); ++q)
    g[q] = static_cast<float>(q % 7) - 3.0f;
  std::vector<float> e_nchw(x.size()), e_nhwc(x.size()), gr_nchw(x.size()), gr_nhwc(x.size());
  const lol::Options o = options_for(k);
  lol::edges(o, {k.b, k.c, k.h, k.w, lol::Layout::nchw}, x.data(), e_nchw.data());
  lol::edges_backward(o, {k.b, k.c, k.h, k.w, lol::Layout::nchw}, x.data(), g.data(),
                      gr_nchw.data());
  const auto x_t = ref::nchw_to_nhwc(x, d), g_t = ref::nchw_to_nhwc(g, d);
  lol::edges(o, {k.b, k.c, k.h, k.w, lol::Layout::nhwc}, x_t.data(), e_nhwc.data());
  lol::edges_backward(o, {k.b, k.c, k.h, k.w, lol::Layout::nhwc}, x_t.data(), g_t.data(),
                      gr_nhwc.data());
  EXPECT_EQ(ref::nhwc_to_nchw(e_nhwc, d), e_nchw);
  EXPECT_EQ(ref::nhwc_to_nchw(gr_nhwc, d), gr_nchw);
}

INSTANTIATE_TEST_SUITE_P(OddSizes, EdgesVsReference,
                         ::testing::Values(EdgeCase{1, 1, 1, 1, false, 0.05f, -1, 1},
                                           EdgeCase{1, 1, 1, 7, false, 0.05f, -1, 1},
                                           EdgeCase{1, 2, 7, 1, true, 0.05f, -1, 1},
                                           EdgeCase{2, 3, 2, 2, false, 0.0f, -1, 1},
                                           EdgeCase{1, 3, 63, 65, false, 0.05f, -1, 1},
                                           EdgeCase{2, 3, 63, 65, true, 0.05f, -1, 1},
                                           EdgeCase{1, 1, 64, 64, false, 0.3f, 0, 255},
                                           EdgeCase{3, 2, 17, 33, true, 0.0f, 0, 1},
                                           EdgeCase{2, 1, 5, 31, false, 0.9f, -1, 1}));

// Widths of whole vectors, where AVX-512 keeps each row's intermediate vectors in registers with
// no masked vector at the end (edges_kernels.inl; the odd widths above end in one): one vector
// (both ends in it), groups of four and the single vectors after them, one row and a few; and whole
// AVX2 vectors. Rows of exactly four (64 wide) have an unrolled backward of their own.
INSTANTIATE_TEST_SUITE_P(WholeVectorWidths, EdgesVsReference,
                         ::testing::Values(EdgeCase{1, 2, 1, 16, false, 0.05f, -1, 1},
                                           EdgeCase{2, 1, 5, 16, true, 0.05f, -1, 1},
                                           EdgeCase{1, 3, 7, 48, false, 0.0f, -1, 1},
                                           EdgeCase{1, 1, 9, 80, true, 0.05f, -1, 1},
                                           EdgeCase{2, 2, 3, 32, false, 0.05f, 0, 1},
                                           EdgeCase{1, 1, 2, 8, false, 0.05f, -1, 1},
                                           EdgeCase{1, 2, 2, 32, true, 0.05f, -1, 1},
                                           EdgeCase{1, 1, 6, 24, true, 0.0f, -1, 1},
                                           EdgeCase{1, 2, 5, 64, true, 0.05f, -1, 1}));

TEST(Edges, FullContrastStraightEdgeIsOne) {
  // A vertical step from lo to hi: the two columns beside it have u = 1, E = 1; the rest 0.
  for (bool central : {false, true}) {
    const int64_t h = 6, w = 8;
    std::vector<float> x(h * w);
    for (int64_t i = 0; i < h; ++i)
      for (int64_t j = 0; j < w; ++j)
        x[i * w + j] = j < 4 ? -1.0f : 1.0f;
    std::vector<float> e(x.size());
    lol::Options o;
    o.gradient_operator = central ? lol::GradientOperator::central : lol::GradientOperator::sobel;
    lol::edges(o, {1, 1, h, w, lol::Layout::nchw}, x.data(), e.data());
    for (int64_t i = 0; i < h; ++i) {
      for (int64_t j = 0; j < w; ++j) {
        EXPECT_EQ(e[i * w + j], (j == 3 || j == 4) ? 1.0f : 0.0f) << i << "," << j;
      }
    }
  }
}

TEST(Edges, EveryAcceptedValueRangeGivesTheSameE) {
  // Steps of several contrasts (one inside the dead zone), vertical and diagonal, in [0, R] for
  // R = 2^k from the smallest accepted range to the largest: every value scales by a power of
  // two, so E, and its gradient times R, must be the same bits as for R = 1. (The squares in E
  // underflowed or overflowed at the old bounds, 1e-30 and 8e37: E = 0 or 1 for every edge.)
  const int64_t h = 12, w = 20;
  std::vector<float> unit(h * w);
  for (int64_t i = 0; i < h; ++i) {
    for (int64_t j = 0; j < w; ++j) {
      const float contrast = j < 5 ? 1.0f : j < 10 ? 0.5f : j < 15 ? 0.2f : 0.04f;
      unit[i * w + j] = (j % 5 >= 2) != (i + j < 12) ? contrast : 0.0f;
    }
  }
  for (bool central : {false, true}) {
    lol::Options o;
    o.gradient_operator = central ? lol::GradientOperator::central : lol::GradientOperator::sobel;
    o.value_lo = 0.0f;
    const lol::Shape shape{1, 1, h, w, lol::Layout::nchw};
    std::vector<float> e_unit(unit.size()), g_unit(unit.size()), ones(unit.size(), 1.0f);
    o.value_hi = 1.0f;
    lol::edges(o, shape, unit.data(), e_unit.data());
    lol::edges_backward(o, shape, unit.data(), ones.data(), g_unit.data());
    ASSERT_GT(std::count(e_unit.begin(), e_unit.end(), 1.0f), 0);
    ASSERT_GT(std::count_if(e_unit.begin(), e_unit.end(), [](float v) { return v > 0 && v < 1; }),
              0);
    for (int k : {-53, -26, -8, 8, 26, 53}) {
      const float range = std::ldexp(1.0f, k);
      std::vector<float> x(unit.size()), e(unit.size()), g(unit.size());
      for (size_t p = 0; p < x.size(); ++p)
        x[p] = unit[p] * range;
      o.value_hi = range;
      lol::edges(o, shape, x.data(), e.data());
      lol::edges_backward(o, shape, x.data(), ones.data(), g.data());
      for (float& v : g)
        v *= range;
      EXPECT_EQ(e, e_unit) << "range 2^" << k << (central ? ", central" : ", Sobel");
      EXPECT_EQ(g, g_unit) << "range 2^" << k << (central ? ", central" : ", Sobel");
    }
    for (int k : {-60, 60}) {
      o.value_hi = std::ldexp(1.0f, k);
      std::vector<float> x(unit.size()), e(unit.size(), -7.0f);
      EXPECT_THROW(lol::edges(o, shape, x.data(), e.data()), lol::Error) << "range 2^" << k;
      EXPECT_EQ(e, std::vector<float>(unit.size(), -7.0f)) << "nothing written";
    }
  }
}

TEST(Edges, RipplesUnderTheDeadZoneAreExactlyZero) {
  const int64_t h = 16, w = 19;
  std::vector<float> x(h * w);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> ripple(-0.02f, 0.02f);  // |Sobel| <= 0.16 < 0.05 * 8
  for (float& v : x)
    v = 0.3f + ripple(rng);
  std::vector<float> e(x.size(), 1.0f), grad(x.size(), 1.0f), g(x.size(), 1.0f);
  lol::edges({}, {1, 1, h, w, lol::Layout::nchw}, x.data(), e.data());
  lol::edges_backward({}, {1, 1, h, w, lol::Layout::nchw}, x.data(), g.data(), grad.data());
  for (size_t q = 0; q < x.size(); ++q) {
    EXPECT_EQ(e[q], 0.0f);
    EXPECT_EQ(grad[q], 0.0f);
  }
}

// E as the kernels compute it, in float, operation for operation (replicate padding, Sobel or
// central, then sqrt, the ramp and the clamp), for the bit-for-bit check at the dead zone's edge.
float float_formula_e(const std::vector<float>& x, int64_t h, int64_t w, int64_t i, int64_t j,
                      bool central, float offset, float ramp_scale) {
  auto at = [&](int64_t r, int64_t c) {
    return x[std::clamp<int64_t>(r, 0, h - 1) * w + std::clamp<int64_t>(c, 0, w - 1)];
  };
  auto s = [&](int64_t c) {
    return central ? at(i, c) : (at(i - 1, c) + at(i + 1, c)) + (at(i, c) + at(i, c));
  };
  auto d = [&](int64_t c) { return at(i + 1, c) - at(i - 1, c); };
  const float gx = central ? (s(j + 1) - s(j - 1)) * 0.5f : s(j + 1) - s(j - 1);
  const float gy = central ? d(j) * 0.5f : (d(j - 1) + d(j + 1)) + (d(j) + d(j));
  const float ramp = (std::sqrt(gx * gx + gy * gy) - offset) * ramp_scale;
  const float clamped = ramp > 0.0f ? ramp : 0.0f;  // maxps: NaN and ties give the 0
  return clamped < 1.0f ? clamped : 1.0f;
}

TEST(Edges, DeadZoneEdgeIsTheFloatFormulaBitForBit) {
  // Steps whose response is within a few ulps of the dead zone's edge, vertical and diagonal,
  // the step inside a vector and in the scalar tail: there float rounding decides between E = 0
  // and a tiny E > 0, and every target must give the float formula's bits (as any shortcut
  // around the sqrt would have to: performance_notes.md). Both operators, default range.
  for (bool central : {false, true}) {
    lol::Options o;
    o.gradient_operator = central ? lol::GradientOperator::central : lol::GradientOperator::sobel;
    const float range = o.value_hi - o.value_lo, t = o.edge_threshold;
    const float full = central ? range * 0.5f : range * 4.0f;
    const float offset = t * full;
    float ramp_scale = 1.0f / ((1.0f - t) * full);  // as edge_params() makes it (src/edges.cpp)
    while ((full - offset) * ramp_scale < 1.0f)
      ramp_scale = std::nextafter(ramp_scale, 2.0f);
    // The amplitude whose vertical step's response is offset: 4a (Sobel), a / 2 (central).
    const float a0 = central ? offset * 2.0f : offset / 4.0f;
    const int64_t h = 6, w = 21;
    int64_t zero_near_edge = 0, positive_near_edge = 0;
    for (int pattern = 0; pattern < 2; ++pattern) {
      for (int step = -48; step <= 48; ++step) {
        float a = a0;
        for (int k = 0; k < std::abs(step); ++k)
          a = std::nextafter(a, step < 0 ? 0.0f : 1.0f);
        if (pattern == 1) a *= 0.75f;  // diagonal: gx and gy both nonzero, another crossing
        // The step from column 10 (inside a vector), then from column 18 (in the scalar tail of
        // AVX2 and AVX-512 rows of 21); its response is in the column before it and its own.
        for (const int64_t step_column : {10, 18}) {
          std::vector<float> x(h * w);
          for (int64_t i = 0; i < h; ++i)
            for (int64_t j = 0; j < w; ++j)
              x[i * w + j] =
                  (pattern == 0 ? j >= step_column : i + j >= step_column + 2) ? a : 0.0f;
          std::vector<float> e(x.size(), -1.0f);
          lol::edges(o, {1, 1, h, w, lol::Layout::nchw}, x.data(), e.data());
          for (int64_t i = 0; i < h; ++i) {
            for (int64_t j = 0; j < w; ++j) {
              const float expect = float_formula_e(x, h, w, i, j, central, offset, ramp_scale);
              const float got = e[i * w + j];
              ASSERT_EQ(std::memcmp(&got, &expect, sizeof got), 0)
                  << "central " << central << " pattern " << pattern << " step " << step << " at "
                  << i << "," << j << ": " << got << " vs " << expect;
              if (pattern == 0 && std::abs(step) <= 2 && j == step_column - 1) {
                (expect == 0.0f ? zero_near_edge : positive_near_edge) += 1;
              }
            }
          }
        }
      }
    }
    // The walk crosses the edge: a few ulps on either side of it were both seen.
    EXPECT_GT(zero_near_edge, 0) << "central " << central;
    EXPECT_GT(positive_near_edge, 0) << "central " << central;
  }
}

TEST(Edges, BackwardMatchesFiniteDifferences) {
  // d/dx of sum_p g[p] E(x)[p], by central differences of the double reference, at coordinates
  // where no pixel changes regime between x - h and x + h.
  for (bool central : {false, true}) {
    const EdgeCase k{1, 2, 9, 11, central, 0.05f, -1, 1};
    const ref::Params p = params_for(k);
    const auto x = sprite_batch(k, 21);
    std::vector<float> g(x.size());
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
    for (float& v : g)
      v = uniform(rng);
    std::vector<float> grad(x.size());
    lol::edges_backward(options_for(k), {k.b, k.c, k.h, k.w, lol::Layout::nchw}, x.data(), g.data(),
                        grad.data());
    const int64_t n = k.h * k.w;
    auto objective = [&](const std::vector<double>& xd, std::vector<int>* regime) {
      double total = 0.0;
      for (int64_t plane = 0; plane < k.c; ++plane) {
        const auto ep = ref::edges_plane(p, xd.data() + plane * n, k.h, k.w);
        for (int64_t q = 0; q < n; ++q) {
          total += g[plane * n + q] * ep.e[q];
          if (regime) {
            regime->push_back(ep.u[q] <= p.threshold ? 0 : ep.u[q] < 1.0 ? 1 : 2);
          }
        }
      }
      return total;
    };
    const double step = 1e-5;
    int checked = 0;
    for (size_t q = 0; q < x.size(); ++q) {
      auto plus = ref::to_double(x), minus = ref::to_double(x);
      plus[q] += step;
      minus[q] -= step;
      std::vector<int> r0, r1, r2;
      objective(ref::to_double(x), &r0);
      const double f1 = objective(plus, &r1), f2 = objective(minus, &r2);
      if (r0 != r1 || r0 != r2) continue;
      const double fd = (f1 - f2) / (2 * step);
      EXPECT_NEAR(grad[q], fd, 1e-4 + 1e-3 * std::fabs(fd)) << "element " << q;
      checked += fd != 0.0;
    }
    EXPECT_GT(checked, 20) << "too few coordinates with a non-zero gradient were checked";
  }
}

TEST(Edges, BadInputThrowsBeforeWriting) {
  std::vector<float> x(12, 0.0f), e(12, 5.0f);
  lol::Options o;
  o.edge_threshold = 1.0f;
  try {
    lol::edges(o, {1, 1, 3, 4, lol::Layout::nchw}, x.data(), e.data());
    FAIL() << "expected lol::Error";
  } catch (const lol::Error& err) {
    EXPECT_EQ(err.status(), lol::Status::invalid_argument);
    EXPECT_NE(std::string(err.what()).find("lol::edges: options.edge_threshold = 1"),
              std::string::npos)
        << err.what();
  }
  for (float v : e)
    EXPECT_EQ(v, 5.0f);
}

}  // namespace
