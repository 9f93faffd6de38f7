// DESIGN.md's properties of the loss (from the paper's Section 4.3), as tests:
//   1. zero set (small kappa): L_b = 0 <=> the two support inclusions hold on supp(M);
//   2. mode selection: the pixel average of two in-cone translates costs more than either (kappa =
//   1),
//      all three cost 0 with small kappa, and an average with an out-of-cone translate costs > 0
//      for every kappa;
//   3. the gradient matches finite differences (tests/test_loss.cpp, LossGradient);
//   4. L and the gradient are 0 wherever w_b = 0 (sigma_b >= sigma_gate).
#include <gtest/gtest.h>

#include <lol/dilate.hpp>
#include <lol/edges.hpp>
#include <lol/loss.hpp>

#include <random>

#include "reference.hpp"

namespace {

struct Frames {
  int64_t b, c, h, w;
  std::vector<float> pred, prev;
  lol::Shape shape() const { return {b, c, h, w, lol::Layout::nchw}; }
  int64_t plane() const { return h * w; }
};

struct Terms {
  float loss;
  std::vector<float> emerge, vanish, grad;
};

Terms evaluate(const Frames& f, const std::vector<int32_t>& radius, float kappa,
               const std::vector<float>* mask = nullptr,
               const std::vector<float>* sigma = nullptr) {
  lol::Options o;
  o.cone_sharpness = kappa;
  o.reduction = lol::Reduction::sum;
  Terms t;
  t.emerge.resize(f.b);
  t.vanish.resize(f.b);
  t.grad.resize(f.pred.size());
  lol::LossInputs in;
  in.pred = f.pred.data();
  in.prev = f.prev.data();
  in.radius = radius.data();
  in.mask = mask ? mask->data() : nullptr;
  in.sigma = sigma ? sigma->data() : nullptr;
  t.loss = lol::loss(o, f.shape(), in, {t.emerge.data(), t.vanish.data(), t.grad.data()});
  return t;
}

// supp(E(a)) within Dilate_r(supp(E(b))) on the pixels where mask > 0, for every channel of sample
// s.
bool support_within(const Frames& f, const std::vector<float>& e_a, const std::vector<float>& e_b,
                    int64_t s, int32_t r, const std::vector<float>* mask) {
  const int64_t n = f.plane();
  std::vector<float> support(n), dilated(n);
  for (int64_t c = 0; c < f.c; ++c) {
    const int64_t off = (s * f.c + c) * n;
    for (int64_t q = 0; q < n; ++q)
      support[q] = e_b[off + q] > 0.0f ? 1.0f : 0.0f;
    lol::dilate({1, 1, f.h, f.w, lol::Layout::nchw}, support.data(), r, dilated.data());
    for (int64_t q = 0; q < n; ++q) {
      const bool masked_in = mask == nullptr || (*mask)[q] > 0.0f;
      if (masked_in && e_a[off + q] > 0.0f && dilated[q] == 0.0f) return false;
    }
  }
  return true;
}

TEST(Property1, ZeroSetIsTheFinitePropagationSet) {
  // Crisp sprite frames moved by 0..4 pixels at radii 0..3, with and without a mask that hides a
  // spawn: L_b = 0 exactly when both inclusions hold.
  std::mt19937 rng(41);
  int zeros = 0, positives = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Frames f{4, 2, 20, 23, {}, {}};
    std::vector<double> pred(f.b * f.c * f.plane()), prev(pred.size());
    std::vector<int32_t> radius(f.b);
    std::uniform_int_distribution<int> shift(-4, 4), rad(0, 3), coin(0, 1);
    for (int64_t s = 0; s < f.b; ++s) {
      auto sprites = ref::random_sprites(rng, 3, f.c, f.h, f.w);
      ref::draw_sprites(sprites, f.c, f.h, f.w, 0, 0, 0.0, 0.0, rng,
                        prev.data() + s * f.c * f.plane());
      if (coin(rng)) sprites.push_back({1, 1, 3, 3, std::vector<double>(f.c, 0.9)});  // spawn
      const int dy = shift(rng), dx = shift(rng);  // sequenced: same data for every compiler
      ref::draw_sprites(sprites, f.c, f.h, f.w, dy, dx, 0.0, 0.0, rng,
                        pred.data() + s * f.c * f.plane());
      radius[s] = rad(rng);
    }
    f.pred = ref::to_float(pred);
    f.prev = ref::to_float(prev);
    std::vector<float> mask(f.plane(), 1.0f);
    for (int64_t i = 0; i < 6; ++i)
      for (int64_t j = 0; j < 6; ++j)
        mask[i * f.w + j] = 0.0f;  // hides the spawn's corner
    const bool use_mask = trial % 2 == 1;

    std::vector<float> e_pred(f.pred.size()), e_prev(f.prev.size());
    lol::edges({}, f.shape(), f.pred.data(), e_pred.data());
    lol::edges({}, f.shape(), f.prev.data(), e_prev.data());
    float smallest = 1.0f;
    for (const auto* e : {&e_pred, &e_prev})
      for (float v : *e)
        if (v > 0.0f) smallest = std::min(smallest, v);
    const float kappa = 0.5f * smallest;  // below the smallest non-zero E
    const Terms t = evaluate(f, radius, kappa, use_mask ? &mask : nullptr);
    for (int64_t s = 0; s < f.b; ++s) {
      const auto* m = use_mask ? &mask : nullptr;
      const bool inside = support_within(f, e_pred, e_prev, s, radius[s], m) &&
                          support_within(f, e_prev, e_pred, s, radius[s], m);
      const bool zero = t.emerge[s] == 0.0f && t.vanish[s] == 0.0f;
      EXPECT_EQ(zero, inside) << "trial " << trial << " sample " << s << " r = " << radius[s];
      (zero ? zeros : positives)++;
    }
  }
  EXPECT_GT(zeros, 20);
  EXPECT_GT(positives, 20);
}

// A frame of full-contrast sprites (lo = -1, hi = 1).
std::vector<double> crisp_frame(int64_t c, int64_t h, int64_t w, int64_t dy, int64_t dx) {
  std::vector<double> x(c * h * w);
  std::mt19937 unused(0);
  const std::vector<ref::Sprite> sprites = {{5, 5, 9, 10, std::vector<double>(c, 1.0)},
                                            {20, 18, 8, 8, std::vector<double>(c, 1.0)}};
  ref::draw_sprites(sprites, c, h, w, dy, dx, -1.0, 0.0, unused, x.data());
  return x;
}

// pred holds, per sample: T_d1 x, T_d2 x, (T_d1 x + T_d2 x) / 2; prev is x for all three.
Frames modes_and_average(int64_t d1y, int64_t d1x, int64_t d2y, int64_t d2x) {
  Frames f{3, 2, 34, 36, {}, {}};
  const auto x = crisp_frame(f.c, f.h, f.w, 0, 0);
  const auto m1 = crisp_frame(f.c, f.h, f.w, d1y, d1x), m2 = crisp_frame(f.c, f.h, f.w, d2y, d2x);
  std::vector<double> pred, prev;
  for (int s = 0; s < 3; ++s)
    prev.insert(prev.end(), x.begin(), x.end());
  pred.insert(pred.end(), m1.begin(), m1.end());
  pred.insert(pred.end(), m2.begin(), m2.end());
  for (size_t q = 0; q < m1.size(); ++q)
    pred.push_back(0.5 * (m1[q] + m2[q]));
  f.pred = ref::to_float(pred);
  f.prev = ref::to_float(prev);
  return f;
}

TEST(Property2, TheLossPrefersACrispModeToTheBlur) {
  // ||d1||, ||d2|| <= r < ||d1 - d2|| (Chebyshev).
  const int32_t r = 2;
  const Frames f = modes_and_average(0, 2, 1, -2);
  const std::vector<int32_t> radius(3, r);
  const Terms soft = evaluate(f, radius, 1.0f);
  const float mode1 = soft.emerge[0] + soft.vanish[0], mode2 = soft.emerge[1] + soft.vanish[1];
  const float average = soft.emerge[2] + soft.vanish[2];
  EXPECT_GT(average, std::max(mode1, mode2)) << mode1 << " " << mode2 << " " << average;
  // The support form: modes and their average all lie in the cone; nothing is penalised.
  const Terms sharp = evaluate(f, radius, 1e-4f);
  for (int s = 0; s < 3; ++s) {
    EXPECT_EQ(sharp.emerge[s], 0.0f) << s;
    EXPECT_EQ(sharp.vanish[s], 0.0f) << s;
  }
}

TEST(Property2, AnAverageWithAnOutOfConeModeCostsForEveryKappa) {
  const int32_t r = 2;
  const Frames f = modes_and_average(0, 1, 0, 5);  // ||d2|| = 5 > r
  const std::vector<int32_t> radius(3, r);
  for (float kappa : {1.0f, 0.5f, 0.1f, 0.01f, 1e-4f}) {
    const Terms t = evaluate(f, radius, kappa);
    EXPECT_GT(t.emerge[2] + t.vanish[2], 0.0f) << "kappa " << kappa;
  }
}

TEST(Property4, GatedSamplesCostNothingAndGetNoGradient) {
  Frames f = modes_and_average(0, 2, 1, 5);
  const std::vector<int32_t> radius(3, 2);
  // Sample 1 (a translate outside the cone) and sample 2 (the blur) have positive terms.
  const std::vector<float> sigma = {7.0f, 1.0f, 0.25f};  // w = 0, 0, 0.75
  const Terms gated = evaluate(f, radius, 1.0f, nullptr, &sigma);
  const Terms open = evaluate(f, radius, 1.0f);
  const int64_t frame = f.c * f.plane();
  for (int s : {0, 1}) {
    for (int64_t q = 0; q < frame; ++q)
      ASSERT_EQ(gated.grad[s * frame + q], 0.0f) << s;
  }
  EXPECT_GT(gated.emerge[1] + gated.vanish[1], 0.0f) << "terms are reported unweighted";
  EXPECT_EQ(gated.emerge[1], open.emerge[1]);
  bool any = false;
  for (int64_t q = 0; q < frame; ++q) {
    EXPECT_FLOAT_EQ(gated.grad[2 * frame + q], 0.75f * open.grad[2 * frame + q]);
    any |= gated.grad[2 * frame + q] != 0.0f;
  }
  EXPECT_TRUE(any);
  lol::Options o;
  o.reduction = lol::Reduction::sum;
  // L = lambda / B * 0.75 * (emerge_2 + vanish_2).
  EXPECT_FLOAT_EQ(gated.loss, o.lambda / 3.0f * 0.75f * (open.emerge[2] + open.vanish[2]));

  // Every sample gated: L = 0, gradient 0, even without asking for the terms.
  const std::vector<float> all_gated(3, 1.5f);
  std::vector<float> grad(f.pred.size(), 3.0f);
  lol::LossInputs in;
  in.pred = f.pred.data();
  in.prev = f.prev.data();
  in.radius = radius.data();
  in.sigma = all_gated.data();
  lol::LossOutputs out;
  out.grad_pred = grad.data();
  EXPECT_EQ(lol::loss(o, f.shape(), in, out), 0.0f);
  for (float g : grad)
    ASSERT_EQ(g, 0.0f);
}

}  // namespace
