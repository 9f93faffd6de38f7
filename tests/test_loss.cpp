// lol::loss against the double-precision reference (tests/reference.hpp): value, per-sample terms
// and gradient across options; the gradient against central finite differences; layouts,
// thread counts and repeated runs bitwise identical.
#include <gtest/gtest.h>

#include <lol/edges.hpp>
#include <lol/error.hpp>
#include <lol/loss.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <thread>

#include "reference.hpp"

namespace {

struct Case {
  ref::Dims dims;
  float kappa = 1.0f;
  bool central = false;
  bool sum = false;
  bool masked = false;
  bool gated = false;
  std::vector<int32_t> radius;
  float threshold = 0.05f;
};

// A batch of sprite transitions: prev has sprites, pred the same sprites moved by a few pixels
// (different per sample, some beyond the radius), a sprite that appears, and noise.
struct Batch {
  std::vector<float> pred, prev, mask, sigma;
};

Batch make_batch(const Case& k, uint32_t seed) {
  const ref::Dims& d = k.dims;
  std::mt19937 rng(seed);
  std::vector<double> pred(d.size()), prev(d.size());
  std::uniform_int_distribution<int64_t> shift(-3, 3);
  for (int64_t b = 0; b < d.b; ++b) {
    auto sprites = ref::random_sprites(rng, 3, d.c, d.h, d.w);
    const int64_t off = b * d.c * d.plane();
    ref::draw_sprites(sprites, d.c, d.h, d.w, 0, 0, 0.0, 0.01, rng, prev.data() + off);
    auto moved = sprites;
    moved.push_back(ref::random_sprites(rng, 1, d.c, d.h, d.w)[0]);  // a spawn
    const int64_t dy = shift(rng), dx = shift(rng);  // sequenced: same data for every compiler
    ref::draw_sprites(moved, d.c, d.h, d.w, dy, dx, 0.0, 0.01, rng, pred.data() + off);
  }
  Batch batch{ref::to_float(pred), ref::to_float(prev), {}, {}};
  if (k.masked) {
    std::uniform_real_distribution<float> m(0.0f, 1.0f);
    batch.mask.resize(d.plane());
    for (float& v : batch.mask)
      v = m(rng);
    for (int64_t j = 0; j < std::min<int64_t>(d.w, 4); ++j)
      batch.mask[j] = 0.0f;  // a HUD row
  }
  if (k.gated) {
    batch.sigma.resize(d.b);
    for (int64_t b = 0; b < d.b; ++b)
      batch.sigma[b] = 0.4f * static_cast<float>(b % 4);  // 1.2 gated
  }
  return batch;
}

void PrintTo(const Case& k, std::ostream* os) {
  *os << "(" << k.dims.b << ", " << k.dims.c << ", " << k.dims.h << ", " << k.dims.w << ") kappa "
      << k.kappa << (k.central ? " central" : " sobel") << (k.sum ? " sum" : " mean")
      << (k.masked ? " masked" : "") << (k.gated ? " gated" : "") << " t " << k.threshold;
}

lol::Options options_for(const Case& k) {
  lol::Options o;
  o.cone_sharpness = k.kappa;
  o.gradient_operator = k.central ? lol::GradientOperator::central : lol::GradientOperator::sobel;
  o.reduction = k.sum ? lol::Reduction::sum : lol::Reduction::mean;
  o.edge_threshold = k.threshold;
  o.lambda = 0.5f;
  return o;
}

ref::Params params_for(const Case& k) {
  ref::Params p;
  p.kappa = k.kappa;
  p.central = k.central;
  p.mean = !k.sum;
  p.threshold = k.threshold;
  p.lambda = 0.5;
  return p;
}

struct Result {
  float loss = 0.0f;
  std::vector<float> emerge, vanish, grad;
};

Result run(const Case& k, const Batch& batch, lol::Layout layout = lol::Layout::nchw,
           int32_t threads = 0, bool with_grad = true) {
  const ref::Dims& d = k.dims;
  Result r;
  r.emerge.assign(d.b, -1.0f);
  r.vanish.assign(d.b, -1.0f);
  if (with_grad) r.grad.assign(d.size(), -1.0f);
  lol::Options o = options_for(k);
  o.num_threads = threads;
  lol::LossInputs in;
  const bool nhwc = layout == lol::Layout::nhwc;
  const auto pred = nhwc ? ref::nchw_to_nhwc(batch.pred, d) : batch.pred;
  const auto prev = nhwc ? ref::nchw_to_nhwc(batch.prev, d) : batch.prev;
  in.pred = pred.data();
  in.prev = prev.data();
  in.mask = batch.mask.empty() ? nullptr : batch.mask.data();
  in.sigma = batch.sigma.empty() ? nullptr : batch.sigma.data();
  in.radius = k.radius.data();
  lol::LossOutputs out;
  out.emerge = r.emerge.data();
  out.vanish = r.vanish.data();
  out.grad_pred = with_grad ? r.grad.data() : nullptr;
  r.loss = lol::loss(o, {d.b, d.c, d.h, d.w, layout}, in, out);
  if (nhwc && with_grad) r.grad = ref::nhwc_to_nchw(r.grad, d);
  return r;
}

ref::LossResult reference(const Case& k, const Batch& batch, bool with_margin = false) {
  const auto mask = ref::to_double(batch.mask), sigma = ref::to_double(batch.sigma);
  std::vector<int64_t> radius(k.radius.begin(), k.radius.end());
  return ref::loss(params_for(k), k.dims, ref::to_double(batch.pred), ref::to_double(batch.prev),
                   batch.mask.empty() ? nullptr : &mask, radius,
                   batch.sigma.empty() ? nullptr : &sigma, with_margin);
}

// A batch whose every pixel is at least `margin` from a kink, so float and double agree on the
// branch everywhere and the gradients can be compared element by element, and which has a
// gradient to compare.
Batch batch_away_from_kinks(const Case& k, double margin, uint32_t first_seed) {
  for (uint32_t seed = first_seed; seed < first_seed + 200; ++seed) {
    Batch b = make_batch(k, seed);
    const auto expect = reference(k, b, true);
    // A 1x1 plane has no edges (replicate padding) and so no gradient; others must have one.
    const bool has_gradient =
        k.dims.plane() == 1 ||
        std::any_of(expect.grad.begin(), expect.grad.end(), [](double g) { return g != 0.0; });
    if (expect.margin > margin && has_gradient) return b;
  }
  ADD_FAILURE() << "no batch away from kinks found";
  return make_batch(k, first_seed);
}

class LossVsReference : public ::testing::TestWithParam<Case> {};

TEST_P(LossVsReference, ValueTermsAndGradientMatch) {
  const Case k = GetParam();
  const Batch batch = batch_away_from_kinks(k, 2e-5, 100);
  const Result r = run(k, batch);
  const auto expect = reference(k, batch);
  EXPECT_NEAR(r.loss, expect.loss, 1e-5 * std::fabs(expect.loss) + 1e-12);
  for (int64_t b = 0; b < k.dims.b; ++b) {
    EXPECT_NEAR(r.emerge[b], expect.emerge[b], 1e-5 * std::fabs(expect.emerge[b]) + 1e-9) << b;
    EXPECT_NEAR(r.vanish[b], expect.vanish[b], 1e-5 * std::fabs(expect.vanish[b]) + 1e-9) << b;
  }
  double scale = 0.0;
  for (double g : expect.grad)
    scale = std::max(scale, std::fabs(g));
  // A 1x1 plane has no edges (replicate padding), so no gradient; every other case has one.
  if (k.dims.plane() > 1) {
    ASSERT_GT(scale, 0.0) << "the case should have a gradient";
  }
  for (size_t q = 0; q < expect.grad.size(); ++q) {
    ASSERT_NEAR(r.grad[q], expect.grad[q], 1e-5 * scale) << "element " << q;
  }
}

TEST_P(LossVsReference, ValueAloneEqualsValueWithGradient) {
  const Case k = GetParam();
  const Batch batch = make_batch(k, 7);
  const Result with = run(k, batch), without = run(k, batch, lol::Layout::nchw, 0, false);
  EXPECT_EQ(with.loss, without.loss);
  EXPECT_EQ(with.emerge, without.emerge);
  EXPECT_EQ(with.vanish, without.vanish);
}

TEST_P(LossVsReference, LayoutsAgreeBitwise) {
  const Case k = GetParam();
  const Batch batch = make_batch(k, 8);
  const Result a = run(k, batch, lol::Layout::nchw), b = run(k, batch, lol::Layout::nhwc);
  EXPECT_EQ(a.loss, b.loss);
  EXPECT_EQ(a.emerge, b.emerge);
  EXPECT_EQ(a.vanish, b.vanish);
  EXPECT_EQ(0, std::memcmp(a.grad.data(), b.grad.data(), a.grad.size() * sizeof(float)));
}

TEST_P(LossVsReference, BitwiseIdenticalForEveryThreadCountAndRun) {
  const Case k = GetParam();
  const Batch batch = make_batch(k, 9);
  const Result one = run(k, batch, lol::Layout::nchw, 1);
  for (int32_t threads : {1, 2, 3, 8, 0}) {
    for (int repeat = 0; repeat < 2; ++repeat) {
      const Result other = run(k, batch, lol::Layout::nchw, threads);
      EXPECT_EQ(0, std::memcmp(&one.loss, &other.loss, sizeof(float))) << threads;
      EXPECT_EQ(one.emerge, other.emerge);
      EXPECT_EQ(one.vanish, other.vanish);
      EXPECT_EQ(0, std::memcmp(one.grad.data(), other.grad.data(), one.grad.size() * sizeof(float)))
          << threads << " threads";
    }
  }
}

Case make_case(ref::Dims d, std::vector<int32_t> radius) {
  Case k;
  k.dims = d;
  k.radius = std::move(radius);
  return k;
}

std::vector<Case> cases() {
  std::vector<Case> all;
  all.push_back(make_case({2, 3, 16, 17}, {1, 2}));
  // r = 0 and r >= max(H, W). r = 4 runs van Herk's blocks in the row pass, which r = 20's
  // windows, each reaching an end of the row, do not: the loss's workspace, sized for the largest
  // radius, must hold them (it did not on SSE2; the ASan runs see the overrun, src/workspace.cpp).
  Case k = make_case({3, 2, 13, 11}, {0, 4, 20});
  k.kappa = 0.3f;
  all.push_back(k);
  k = make_case({2, 1, 12, 15}, {2, 3});
  k.central = true;
  k.sum = true;
  all.push_back(k);
  k = make_case({4, 2, 14, 9}, {1, 2, 7, 2});  // van Herk rows and columns at r = 7
  k.masked = true;
  k.gated = true;
  all.push_back(k);
  k = make_case({1, 3, 63, 65}, {3});
  k.threshold = 0.1f;
  all.push_back(k);
  // Rows of whole AVX-512 vectors, where the vanish seeds are listed before they are added
  // (dilate_kernels.inl): under the gather's limit at r = 1 and 4, and at r = 8, where the seeds
  // always scatter.
  all.push_back(make_case({3, 2, 24, 64}, {1, 4, 8}));
  all.push_back(make_case({2, 1, 20, 32}, {2, 6}));
  k = make_case({2, 1, 1, 7}, {1, 2});
  all.push_back(k);
  k = make_case({2, 2, 1, 1}, {0, 3});
  all.push_back(k);
  return all;
}

INSTANTIATE_TEST_SUITE_P(Options, LossVsReference, ::testing::ValuesIn(cases()));

// The gradient against central differences of the double reference, in double, at coordinates
// where no pixel changes its piece (E's regime, the arg-max, the cone's saturation) between
// x - h and x + h.
void check_finite_differences(const Case& k, uint32_t seed) {
  const Batch batch = make_batch(k, seed);
  const Result r = run(k, batch);
  const auto base = reference(k, batch);
  double scale = 0.0;
  for (double g : base.grad)
    scale = std::max(scale, std::fabs(g));
  std::vector<size_t> coords;
  for (size_t q = 0; q < base.grad.size(); ++q) {
    if (base.grad[q] != 0.0) coords.push_back(q);
  }
  std::mt19937 rng(seed);
  std::shuffle(coords.begin(), coords.end(), rng);
  coords.resize(std::min<size_t>(coords.size(), 150));
  coords.push_back(0);  // and a few with zero gradient
  coords.push_back(base.grad.size() / 2);
  const double step = 1e-6;
  int checked = 0;
  for (size_t q : coords) {
    Batch plus = batch, minus = batch;
    // Perturb in double through the reference; the library saw the float batch.
    auto pd = ref::to_double(batch.pred), md = ref::to_double(batch.pred);
    pd[q] += step;
    md[q] -= step;
    const auto mask = ref::to_double(batch.mask), sigma = ref::to_double(batch.sigma);
    std::vector<int64_t> radius(k.radius.begin(), k.radius.end());
    auto eval = [&](const std::vector<double>& pred) {
      return ref::loss(params_for(k), k.dims, pred, ref::to_double(batch.prev),
                       batch.mask.empty() ? nullptr : &mask, radius,
                       batch.sigma.empty() ? nullptr : &sigma);
    };
    const auto fp = eval(pd), fm = eval(md);
    if (fp.signature != base.signature || fm.signature != base.signature) continue;
    const double fd = (fp.loss - fm.loss) / (2 * step);
    EXPECT_NEAR(r.grad[q], fd, 1e-3 * std::fabs(fd) + 2e-4 * scale) << "element " << q;
    ++checked;
  }
  EXPECT_GT(checked, 40) << "too few smooth coordinates";
}

TEST(LossGradient, MatchesFiniteDifferencesSoftCone) {
  Case k = make_case({2, 2, 12, 13}, {1, 2});
  k.sum = true;
  check_finite_differences(k, 31);
}

TEST(LossGradient, MatchesFiniteDifferencesSharpConeMaskGateCentral) {
  Case k = make_case({3, 1, 11, 14}, {2, 4, 1});
  k.kappa = 0.2f;
  k.masked = true;
  k.gated = true;
  k.central = true;
  check_finite_differences(k, 32);
}

TEST(LossGradient, MatchesFiniteDifferencesVanHerkRadius) {
  Case k = make_case({1, 2, 20, 18}, {8});  // van Herk in both passes
  k.kappa = 0.5f;
  check_finite_differences(k, 33);
}

TEST(Loss, ReductionSumIsMeanTimesPlaneSize) {
  Case k = make_case({2, 3, 10, 12}, {1, 2});
  const Batch batch = make_batch(k, 3);
  const Result mean = run(k, batch);
  k.sum = true;
  const Result sum = run(k, batch);
  const double n = 3.0 * 10 * 12;
  EXPECT_NEAR(sum.loss, mean.loss * n, 1e-5 * sum.loss);
  for (size_t q = 0; q < sum.grad.size(); ++q) {
    EXPECT_NEAR(sum.grad[q], mean.grad[q] * n, 1e-5 * std::fabs(sum.grad[q]) + 1e-9);
  }
}

TEST(Loss, LambdaScalesValueAndGradientOnly) {
  Case k = make_case({2, 2, 9, 9}, {1, 1});
  const Batch batch = make_batch(k, 4);
  lol::Options o = options_for(k);
  std::vector<float> e1(2), e2(2), g1(k.dims.size()), g2(k.dims.size());
  lol::LossInputs in;
  in.pred = batch.pred.data();
  in.prev = batch.prev.data();
  in.radius = k.radius.data();
  const lol::Shape s{2, 2, 9, 9, lol::Layout::nchw};
  const float l1 = lol::loss(o, s, in, {e1.data(), nullptr, g1.data()});
  o.lambda *= 4.0f;
  const float l2 = lol::loss(o, s, in, {e2.data(), nullptr, g2.data()});
  EXPECT_FLOAT_EQ(l2, 4.0f * l1);
  EXPECT_EQ(e1, e2) << "emerge_b is reported without lambda";
  for (size_t q = 0; q < g1.size(); ++q)
    EXPECT_FLOAT_EQ(g2[q], 4.0f * g1[q]);
}

TEST(Loss, IdenticalFramesCostNothingWithSmallKappa) {
  Case k = make_case({2, 3, 16, 16}, {0, 1});
  k.kappa = 1e-3f;
  Batch batch = make_batch(k, 5);
  batch.pred = batch.prev;
  const Result r = run(k, batch);
  EXPECT_EQ(r.loss, 0.0f);
  for (float g : r.grad)
    EXPECT_EQ(g, 0.0f);
}

TEST(Loss, GradientStaysFiniteDownToTheSmallestKappa) {
  // Below the smallest nonzero E (about 4e-9 here) P_kappa is the support's indicator, and kappa
  // no longer changes the loss or the gradient: the vanish seeds, -E(x) M / kappa, land on
  // arg-maxes where E(pred) = 0, whose E-backward is 0. Down to the subnormals 1 / kappa
  // overflows, and the seeds routed to one pixel can sum past FLT_MAX; the seeds are clamped so
  // that none of it reaches the gradient as inf * 0 = NaN.
  for (int32_t r : {1, 3, 40}) {
    for (const ref::Dims dims : {ref::Dims{2, 3, 8, 8}, ref::Dims{1, 2, 13, 17}}) {
      Case k = make_case(dims, std::vector<int32_t>(dims.b, r));
      k.masked = r == 3;
      const Batch batch = make_batch(k, 21);
      k.kappa = 1e-30f;
      const Result normal = run(k, batch);
      ASSERT_TRUE(std::isfinite(normal.loss));
      for (float kappa :
           {std::numeric_limits<float>::min() * 1.2f, std::numeric_limits<float>::min(), 1e-40f,
            std::numeric_limits<float>::denorm_min()}) {
        k.kappa = kappa;
        const Result tiny = run(k, batch);
        EXPECT_EQ(tiny.loss, normal.loss) << "kappa " << kappa << " r " << r;
        for (size_t q = 0; q < tiny.grad.size(); ++q) {
          ASSERT_TRUE(std::isfinite(tiny.grad[q]))
              << "kappa " << kappa << " r " << r << " element " << q << ": " << tiny.grad[q];
          ASSERT_EQ(tiny.grad[q], normal.grad[q])
              << "kappa " << kappa << " r " << r << " element " << q;
        }
      }
    }
  }
}

// Frames up to +-2^124, the largest check_finite accepts: E's Sobel sums then reach 2^127 and
// stay finite, the squares overflow to inf, and E = 1 with a zero gradient there. Beyond it the
// sums overflowed, inf - inf gave NaN, and so did the gradient (frames of 1e38). Each plane has a
// patch of +-2^124 whose signs go (+, +, -, -) along rows or columns, which puts -4 * 2^124 and
// +4 * 2^124 two pixels apart, in pred at the top left and in prev at the bottom right (the
// boundaries of either are outside the other's cone), and a low-contrast sprite whose edges are
// on E's ramp, where the gradient is not zero.
TEST(Loss, FramesUpToTheLargestAcceptedMagnitudeGiveAFiniteGradient) {
  const float limit = 0x1p124f;
  for (bool central : {false, true}) {
    Case k = make_case({2, 3, 17, 19}, {1, 3});
    k.central = central;
    const ref::Dims& d = k.dims;
    Batch batch{std::vector<float>(d.size(), 0.0f), std::vector<float>(d.size(), 0.0f), {}, {}};
    for (int64_t plane = 0; plane < d.b * d.c; ++plane) {
      for (int64_t i = 0; i < d.h; ++i) {
        for (int64_t j = 0; j < d.w; ++j) {
          const int64_t along = plane % 2 ? i : j;
          const float huge = (along + plane) % 4 < 2 ? limit : -limit;
          const int64_t at = plane * d.h * d.w + i * d.w + j;
          if (i < 6 && j < 7) batch.pred[at] = huge;
          if (i >= d.h - 6 && j >= d.w - 7) batch.prev[at] = huge;
          if (i >= 8 && i < 12 && j >= 3 && j < 8) batch.pred[at] = 0.3f;
          if (i >= 2 && i < 6 && j >= 11 && j < 16) batch.prev[at] = 0.3f;
        }
      }
    }
    const Result result = run(k, batch);
    ASSERT_TRUE(std::isfinite(result.loss)) << "central " << central;
    EXPECT_GT(result.loss, 0.0f) << "central " << central;
    int64_t nonzero = 0;
    for (size_t q = 0; q < result.grad.size(); ++q) {
      ASSERT_TRUE(std::isfinite(result.grad[q]))
          << "central " << central << " element " << q << ": " << result.grad[q];
      nonzero += result.grad[q] != 0.0f;
    }
    EXPECT_GT(nonzero, 0) << "central " << central;
    std::vector<float> e(d.size());
    lol::edges(options_for(k), {d.b, d.c, d.h, d.w, lol::Layout::nchw}, batch.pred.data(),
               e.data());
    for (size_t q = 0; q < e.size(); ++q) {
      ASSERT_TRUE(e[q] >= 0.0f && e[q] <= 1.0f) << "central " << central << " E[" << q << "]";
    }
    // Row 0, column 2 of plane 0: columns 1 and 3 hold +2^124 and -2^124, a full-size edge.
    EXPECT_EQ(e[2], 1.0f) << "central " << central;
  }
}

// The loss's gradient on frames full of exact ties (crisp sprites, whose edges are E = 1 on whole
// runs of pixels; two-level noise), against one built from the library's own float E: each
// window's arg-max searched pixel by pixel (ref::dilate_plane: ties to the smallest (row,
// column)), the seeds summed
// in double, then lol::edges_backward. The double-precision reference (LossVsReference) cannot
// be used here: near-ties in double are not those in float. A seed routed to the wrong pixel of a
// tie moves a whole seed (the size of the gradient's largest entries), not a rounding error.
TEST(Loss, GradientRoutesEveryTieToTheFirstArgMax) {
  std::mt19937 rng(5);
  struct Frames {
    int64_t b, c, h, w;
  };
  for (const Frames f : {Frames{2, 3, 40, 40}, Frames{1, 2, 21, 37}, Frames{1, 2, 17, 5}}) {
    for (int32_t r : {0, 1, 2, 3, 4, 7, 8, 13, 1000}) {
      for (int kind = 0; kind < 3; ++kind) {
        SCOPED_TRACE(std::to_string(f.h) + " x " + std::to_string(f.w) + ", r " +
                     std::to_string(r) + ", frames " + std::to_string(kind));
        const int64_t n = f.h * f.w, planes = f.b * f.c, count = planes * n;
        std::vector<double> pred(static_cast<size_t>(count)), prev(pred.size());
        for (int64_t b = 0; b < f.b; ++b) {
          const auto sprites = ref::random_sprites(rng, 5, f.c, f.h, f.w);
          ref::draw_sprites(sprites, f.c, f.h, f.w, 0, 0, 0.0, 0.0, rng, prev.data() + b * f.c * n);
          ref::draw_sprites(sprites, f.c, f.h, f.w, static_cast<int64_t>(rng() % 5) - 2,
                            static_cast<int64_t>(rng() % 5) - 2, 0.0, 0.0, rng,
                            pred.data() + b * f.c * n);
        }
        if (kind == 1) {  // two levels: many equal E, many equal window maxima
          for (double& v : pred)
            v = rng() % 3 == 0 ? 1.0 : -1.0;
        } else if (kind == 2) {  // vanish seeds nearly everywhere (the gather, not the scatter)
          for (double& v : prev)
            v = rng() % 2 ? 1.0 : -1.0;
          for (double& v : pred)
            v = rng() % 2 ? 0.25 : 0.0;
        }
        const std::vector<float> x_pred = ref::to_float(pred), x_prev = ref::to_float(prev);
        std::vector<float> mask(static_cast<size_t>(n));
        for (float& m : mask)
          m = rng() % 4 == 0 ? 0.0f : (rng() % 2 ? 1.0f : 0.5f);
        for (const float kappa : {1.0f, 0.01f}) {
          lol::Options o;
          o.cone_sharpness = kappa;
          const lol::Shape shape{f.b, f.c, f.h, f.w, lol::Layout::nchw};
          const std::vector<int32_t> radius(static_cast<size_t>(f.b), r);
          const float* m = kappa < 1.0f ? mask.data() : nullptr;
          std::vector<float> grad(pred.size()), e_pred(pred.size()), e_prev(pred.size());
          lol::loss(o, shape, {x_pred.data(), x_prev.data(), m, radius.data(), nullptr},
                    {nullptr, nullptr, grad.data()});
          lol::edges(o, shape, x_pred.data(), e_pred.data());
          lol::edges(o, shape, x_prev.data(), e_prev.data());
          const double norm = 1.0 / static_cast<double>(f.c * n);  // reduction mean
          const double scale = o.lambda / static_cast<double>(f.b) * norm;
          std::vector<float> grad_e(pred.size());
          for (int64_t plane = 0; plane < planes; ++plane) {
            // float to double is exact: the same maxima, the same ties (ref: the first maximum).
            const std::vector<double> ep(e_pred.begin() + plane * n,
                                         e_pred.begin() + (plane + 1) * n);
            const std::vector<double> eq(e_prev.begin() + plane * n,
                                         e_prev.begin() + (plane + 1) * n);
            std::vector<double> d_pred(ep.size()), d_prev(eq.size());
            std::vector<int64_t> arg_pred(ep.size());
            ref::dilate_plane(ep.data(), f.h, f.w, r, d_pred.data(), arg_pred.data());
            ref::dilate_plane(eq.data(), f.h, f.w, r, d_prev.data(), nullptr);
            std::vector<double> g(static_cast<size_t>(n), 0.0);
            for (int64_t p = 0; p < n; ++p) {
              // P and the seed in float, as the kernel makes them; their sums in double.
              const float weight = m ? m[p] : 1.0f;
              g[p] += weight * (1.0f - std::min(static_cast<float>(d_prev[p]) / kappa, 1.0f));
              if (static_cast<float>(d_pred[p]) / kappa < 1.0f) {
                g[arg_pred[p]] -= static_cast<float>(eq[p]) * weight / kappa;
              }
            }
            for (int64_t p = 0; p < n; ++p)
              grad_e[plane * n + p] = static_cast<float>(g[p] * scale);
          }
          std::vector<float> expected(pred.size());
          lol::edges_backward(o, shape, x_pred.data(), grad_e.data(), expected.data());
          float largest = 0.0f;
          for (float v : expected)
            largest = std::max(largest, std::fabs(v));
          if (kappa == 1.0f) {
            ASSERT_GT(largest, 0.0f);  // (a sharp cone may leave no pixel on E's ramp)
          }
          for (size_t q = 0; q < grad.size(); ++q) {
            ASSERT_NEAR(grad[q], expected[q], 1e-4f * largest) << "kappa " << kappa << " at " << q;
          }
        }
      }
    }
  }
}

TEST(Loss, BadRadiusThrowsAndWritesNothing) {
  Case k = make_case({2, 1, 5, 5}, {1, -2});
  const Batch batch = make_batch(k, 6);
  std::vector<float> grad(k.dims.size(), 9.0f), emerge(2, 9.0f);
  lol::LossInputs in;
  in.pred = batch.pred.data();
  in.prev = batch.prev.data();
  in.radius = k.radius.data();
  try {
    lol::loss({}, {2, 1, 5, 5, lol::Layout::nchw}, in, {emerge.data(), nullptr, grad.data()});
    FAIL() << "expected lol::Error";
  } catch (const lol::Error& e) {
    EXPECT_EQ(e.status(), lol::Status::invalid_argument);
    EXPECT_STREQ(e.what(), "lol::loss: radius[1] = -2, must be >= 0");
  }
  for (float v : grad)
    EXPECT_EQ(v, 9.0f);
  for (float v : emerge)
    EXPECT_EQ(v, 9.0f);
}

}  // namespace

namespace {

// Calls from several threads at once (each asking for threads of its own: the pool serves one
// call at a time, the others start their own) give the serial results bit for bit.
TEST(Loss, ConcurrentCallsGiveTheSerialResults) {
  Case k = make_case({6, 3, 20, 22}, {1, 2, 4, 8, 3, 0});
  const Batch batch = make_batch(k, 21);
  const Result serial = run(k, batch, lol::Layout::nchw, 1);
  std::vector<Result> results(6);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < results.size(); ++t) {
    threads.emplace_back([&, t] {
      for (int repeat = 0; repeat < 5; ++repeat) {
        results[t] = run(k, batch, lol::Layout::nchw, static_cast<int32_t>(t % 3));
      }
    });
  }
  for (auto& thread : threads)
    thread.join();
  for (const Result& r : results) {
    EXPECT_EQ(0, std::memcmp(&r.loss, &serial.loss, sizeof(float)));
    EXPECT_EQ(r.emerge, serial.emerge);
    EXPECT_EQ(0, std::memcmp(r.grad.data(), serial.grad.data(), r.grad.size() * sizeof(float)));
  }
}

}  // namespace
