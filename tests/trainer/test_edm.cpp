// EDM preconditioning against hand-computed values, the training sigma distribution, the Karras
// schedule DIAMOND samples with, and the sampler's last step.
#include <gtest/gtest.h>

#include <cmath>

#include "edm.hpp"

namespace {

using lol_trainer::EdmConfig;

TEST(Edm, PreconditionersMatchHandComputedValues) {
  const EdmConfig c;
  // sigma = 0.4: sigma_eff = sqrt(0.16 + 0.09) = 0.5; sd = 0.5; total = 0.5.
  auto p = lol_trainer::precondition(c, 0.4f);
  EXPECT_NEAR(p.c_in, 1.0 / std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(p.c_skip, 0.25 / 0.5, 1e-6);
  EXPECT_NEAR(p.c_out, 0.5 * 0.5 / std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(p.c_noise, std::log(0.5) / 4.0, 1e-6);
  // sigma = 0: only the offset noise, sigma_eff = 0.3; total = 0.34.
  p = lol_trainer::precondition(c, 0.0f);
  EXPECT_NEAR(p.c_in, 1.0 / std::sqrt(0.34), 1e-6);
  EXPECT_NEAR(p.c_skip, 0.25 / 0.34, 1e-6);
  EXPECT_NEAR(p.c_out, 0.3 * 0.5 / std::sqrt(0.34), 1e-6);
  EXPECT_NEAR(p.c_noise, std::log(0.3) / 4.0, 1e-6);
  // sigma = 20: c_skip -> small, c_out -> about sigma_data.
  p = lol_trainer::precondition(c, 20.0f);
  const double s = std::sqrt(400.0 + 0.09), total = s * s + 0.25;
  EXPECT_NEAR(p.c_skip, 0.25 / total, 1e-8);
  EXPECT_NEAR(p.c_out, s * 0.5 / std::sqrt(total), 1e-6);
  // c_skip = sd^2 / T and c_out^2 = s^2 sd^2 / T, so c_out^2 / c_skip = s^2.
  EXPECT_NEAR(p.c_out * p.c_out / p.c_skip, s * s, 1e-2);
}

TEST(Edm, TrainingSigmasFollowTheLogNormalAndAreClipped) {
  const EdmConfig c;
  std::mt19937 rng(1);
  double sum = 0.0, sum_sq = 0.0;
  const int n = 20000;
  float lo = 1e9f, hi = 0.0f;
  for (int k = 0; k < n; ++k) {
    const float s = lol_trainer::sample_sigma(c, rng);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
    sum += std::log(s);
    sum_sq += std::log(s) * std::log(s);
  }
  const double mean = sum / n, stdev = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, -0.4, 0.05);
  EXPECT_NEAR(stdev, 1.2, 0.05);  // clipping at 2e-3 and 20 (|z| > 4.8, 2.8) barely matters
  EXPECT_GE(lo, 2e-3f);
  EXPECT_LE(hi, 20.0f);
}

TEST(Edm, KarrasScheduleAsDiamondSamples) {
  const auto s = lol_trainer::karras_sigmas(3, 2e-3f, 5.0f, 7.0f);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_FLOAT_EQ(s[0], 5.0f);
  EXPECT_NEAR(s[2], 2e-3, 1e-9);
  // The middle one by hand: ((5^(1/7) + 2e-3^(1/7)) / 2)^7.
  const double mid = std::pow((std::pow(5.0, 1.0 / 7) + std::pow(2e-3, 1.0 / 7)) / 2.0, 7.0);
  EXPECT_NEAR(s[1], mid, 1e-5 * mid);
  EXPECT_EQ(s[3], 0.0f);
  EXPECT_GT(s[0], s[1]);
  EXPECT_GT(s[1], s[2]);
}

TEST(Edm, ConditioningIsFourierFeaturesAndOneHotActions) {
  std::vector<float> cond(lol_trainer::kCondDim);
  const int actions[lol_trainer::kHistory] = {0, 2, 1, 2};
  lol_trainer::conditioning(0.25f, actions, cond.data());
  EXPECT_NEAR(cond[0], std::cos(3.14159265358979 * 0.25), 1e-6);
  EXPECT_NEAR(cond[1], std::sin(3.14159265358979 * 0.25), 1e-6);
  EXPECT_NEAR(cond[7], std::sin(3.14159265358979 * 8 * 0.25), 1e-5);
  const float expect[12] = {1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1};
  for (int k = 0; k < 12; ++k)
    EXPECT_EQ(cond[lol_trainer::kNoiseFeatures + k], expect[k]) << k;
}

TEST(Edm, DenoiserIsSkipPlusScaledNetworkOutput) {
  lol_trainer::Denoiser d({}, 8, 4, 1, 3);
  const int batch = 2;
  const int64_t frame = 3 * 8 * 8;
  std::vector<float> x(batch * frame), hist(batch * lol_trainer::kHistory * frame),
      f(batch * frame), xhat(batch * frame);
  std::mt19937 rng(2);
  std::normal_distribution<float> normal;
  for (float& v : x)
    v = normal(rng);
  for (float& v : hist)
    v = normal(rng);
  const float sigma[2] = {0.1f, 3.0f};
  const int actions[8] = {0, 1, 2, 1, 1, 1, 0, 0};
  d.forward(x.data(), sigma, hist.data(), actions, batch, f.data(), xhat.data());
  for (int b = 0; b < batch; ++b) {
    const auto p = lol_trainer::precondition(d.edm(), sigma[b]);
    for (int64_t k = 0; k < frame; k += 17) {
      EXPECT_FLOAT_EQ(xhat[b * frame + k],
                      p.c_skip * x[b * frame + k] + p.c_out * f[b * frame + k]);
    }
  }
}

}  // namespace
