// The network F: its forward pass against a direct convolution written here, its gradients
// against finite differences, determinism (also from two threads), AdamW against hand-computed
// updates, clip_grad_norm, and a tiny network overfitting a random target.
//
// The network has three convolution code paths: Eigen's im2col + GEMM, and AVX2 / AVX-512
// kernels taken when the CPU has them and the image width is a multiple of 16 / 32. The tests
// run on widths 6 (always Eigen), 16 (AVX2 if the CPU has it) and 32 (AVX-512, else AVX2), so
// one run on an AVX-512 machine covers all three; LOL_SIMD=avx2 or sse2 forces lower ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include "lol/simd.hpp"
#include "network.hpp"

namespace {

using lol_trainer::AdamW;
using lol_trainer::Network;
using lol_trainer::NetworkConfig;

std::vector<float> random_vector(size_t n, uint32_t seed, float lo = -1.0f, float hi = 1.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (float& x : v)
    x = u(rng);
  return v;
}

NetworkConfig tiny_config(int height, int width) {
  NetworkConfig c;
  c.in_channels = 2;
  c.cond_dim = 3;
  c.hidden = 4;
  c.hidden_layers = 2;
  c.out_channels = 2;
  c.height = height;
  c.width = width;
  return c;
}

size_t input_size(const NetworkConfig& c, int batch) {
  return static_cast<size_t>(batch) * c.in_channels * c.height * c.width;
}
size_t output_size(const NetworkConfig& c, int batch) {
  return static_cast<size_t>(batch) * c.out_channels * c.height * c.width;
}

// The network written directly from network.cpp's documented layout, in double: 7 nested loops
// per convolution, zero padding, SiLU.
std::vector<double> naive_forward(const NetworkConfig& c, const std::vector<float>& p,
                                  const std::vector<float>& input, const std::vector<float>& cond,
                                  int batch) {
  const int h = c.height, w = c.width;
  std::vector<double> x(input.begin(), input.end());
  size_t off = 0;
  int cin = c.in_channels;
  for (int l = 0; l <= c.hidden_layers; ++l) {
    const bool output = l == c.hidden_layers;
    const int cout = output ? c.out_channels : c.hidden;
    const float* weight = p.data() + off;
    off += static_cast<size_t>(cout) * cin * 9;
    const float* bias = p.data() + off;
    off += cout;
    const float* cond_weight = p.data() + off;
    const float* cond_bias = nullptr;
    if (!output) {
      off += static_cast<size_t>(cout) * c.cond_dim;
      cond_bias = p.data() + off;
      off += cout;
    }
    std::vector<double> y(static_cast<size_t>(batch) * cout * h * w);
    for (int b = 0; b < batch; ++b) {
      for (int co = 0; co < cout; ++co) {
        double channel = bias[co];
        if (!output) {
          channel += cond_bias[co];
          for (int k = 0; k < c.cond_dim; ++k) {
            channel +=
                static_cast<double>(cond_weight[co * c.cond_dim + k]) * cond[b * c.cond_dim + k];
          }
        }
        for (int yy = 0; yy < h; ++yy) {
          for (int xx = 0; xx < w; ++xx) {
            double s = channel;
            for (int ci = 0; ci < cin; ++ci) {
              for (int ky = 0; ky < 3; ++ky) {
                for (int kx = 0; kx < 3; ++kx) {
                  const int sy = yy + ky - 1, sx = xx + kx - 1;
                  if (sy < 0 || sy >= h || sx < 0 || sx >= w) continue;
                  s += static_cast<double>(weight[((co * cin + ci) * 3 + ky) * 3 + kx]) *
                       x[((static_cast<size_t>(b) * cin + ci) * h + sy) * w + sx];
                }
              }
            }
            y[((static_cast<size_t>(b) * cout + co) * h + yy) * w + xx] =
                output ? s : s / (1.0 + std::exp(-s));
          }
        }
      }
    }
    x.swap(y);
    cin = cout;
  }
  EXPECT_EQ(off, p.size()) << "the documented layout accounts for every parameter";
  return x;
}

// sum_i r_i out_i, accumulated in double.
double weighted_sum(const std::vector<float>& out, const std::vector<float>& r) {
  double s = 0.0;
  for (size_t i = 0; i < out.size(); ++i)
    s += static_cast<double>(out[i]) * r[i];
  return s;
}

// ---------------------------------------------------------------------------------------------

TEST(NetworkLayout, ParameterCountAndInitialisation) {
  NetworkConfig c;  // the trainer's defaults: 15 in, 20 cond, 32 hidden, 3 layers, 3 out
  const Network net(c, 7);
  const std::vector<float>& p = net.parameters();
  size_t expected = 0, off = 0;
  int cin = c.in_channels;
  for (int l = 0; l <= c.hidden_layers; ++l) {
    const bool output = l == c.hidden_layers;
    const int cout = output ? c.out_channels : c.hidden;
    const size_t nw = static_cast<size_t>(cout) * cin * 9;
    const double bound = std::sqrt(6.0 / (cin * 9)) * (output ? 0.1 : 1.0);
    double max_abs = 0.0;
    for (size_t i = 0; i < nw; ++i)
      max_abs = std::max(max_abs, std::fabs(double{p[off + i]}));
    EXPECT_LE(max_abs, bound) << "layer " << l;
    EXPECT_GT(max_abs, 0.9 * bound) << "layer " << l << ": the whole range is used";
    off += nw;
    for (int i = 0; i < cout; ++i)
      EXPECT_EQ(p[off + i], 0.0f) << "conv bias, layer " << l;
    off += cout;
    if (!output) {
      for (int i = 0; i < cout * c.cond_dim; ++i) {
        EXPECT_LE(std::fabs(p[off + i]), 0.01f) << "cond weight, layer " << l;
      }
      off += static_cast<size_t>(cout) * c.cond_dim;
      for (int i = 0; i < cout; ++i)
        EXPECT_EQ(p[off + i], 0.0f) << "cond bias, layer " << l;
      off += cout;
    }
    expected += nw + cout + (output ? 0 : static_cast<size_t>(cout) * (c.cond_dim + 1));
    cin = cout;
  }
  EXPECT_EQ(p.size(), expected);
  EXPECT_EQ(p.size(),
            15 * 32 * 9 + 32 + 32 * 21 + 2 * (32 * 32 * 9 + 32 + 32 * 21) + 3 * 32 * 9 + 3);
  // The initial output is small: the last layer is scaled down.
  Network fresh(c, 7);
  const int batch = 2;
  const std::vector<float> input = random_vector(input_size(c, batch), 1);
  const std::vector<float> cond = random_vector(static_cast<size_t>(batch) * c.cond_dim, 2);
  std::vector<float> out(output_size(c, batch));
  fresh.forward(input.data(), cond.data(), batch, out.data());
  double ss = 0.0;
  for (const float v : out)
    ss += static_cast<double>(v) * v;
  EXPECT_LT(std::sqrt(ss / out.size()), 0.3);
}

TEST(NetworkLayout, RejectsAnInvalidConfig) {
  NetworkConfig c;
  c.hidden = 0;
  EXPECT_THROW(Network(c, 1), std::invalid_argument);
  c = NetworkConfig();
  c.width = -1;
  EXPECT_THROW(Network(c, 1), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------

struct ForwardCase {
  int in, cond, hidden, layers, out, height, width, batch;
};

class NetworkForward : public ::testing::TestWithParam<ForwardCase> {};

TEST_P(NetworkForward, MatchesANaiveDirectConvolution) {
  const ForwardCase& f = GetParam();
  NetworkConfig c;
  c.in_channels = f.in;
  c.cond_dim = f.cond;
  c.hidden = f.hidden;
  c.hidden_layers = f.layers;
  c.out_channels = f.out;
  c.height = f.height;
  c.width = f.width;
  Network net(c, 11);
  // Parameters of order one everywhere (biases and cond maps included), so every term matters.
  net.parameters() = random_vector(net.parameters().size(), 12, -0.5f, 0.5f);
  const std::vector<float> input = random_vector(input_size(c, f.batch), 13);
  const std::vector<float> cond = random_vector(static_cast<size_t>(f.batch) * c.cond_dim, 14);
  std::vector<float> out(output_size(c, f.batch), -1.0f);
  net.forward(input.data(), cond.data(), f.batch, out.data());
  const std::vector<double> ref = naive_forward(c, net.parameters(), input, cond, f.batch);
  ASSERT_EQ(ref.size(), out.size());
  double max_err = 0.0, max_ref = 0.0;
  for (size_t i = 0; i < out.size(); ++i) {
    // float sums of at most a few hundred O(1) terms: errors ~1e-6; a wrong tap, channel,
    // border or bias is off by O(0.1).
    ASSERT_NEAR(out[i], ref[i], 1e-4 * (1.0 + std::fabs(ref[i]))) << "element " << i;
    max_err = std::max(max_err, std::fabs(out[i] - ref[i]));
    max_ref = std::max(max_ref, std::fabs(ref[i]));
  }
  EXPECT_GT(max_ref, 0.01) << "a non-trivial output";
  // A second call with another batch size reuses the buffers and gives the same per-sample
  // results.
  std::vector<float> out1(output_size(c, 1));
  net.forward(input.data(), cond.data(), 1, out1.data());
  for (size_t i = 0; i < out1.size(); ++i)
    ASSERT_EQ(out1[i], out[i]) << "element " << i;
}

INSTANTIATE_TEST_SUITE_P(
    NetworkShapes, NetworkForward,
    ::testing::Values(
        // A single convolution (no hidden layer), then full networks; widths 6 (Eigen), 16
        // (AVX2) and 32 (AVX-512); 10 and 3 channels leave partial register tiles.
        ForwardCase{3, 4, 10, 0, 5, 5, 6, 2}, ForwardCase{3, 4, 10, 2, 3, 5, 6, 3},
        ForwardCase{3, 4, 10, 2, 3, 3, 16, 3}, ForwardCase{3, 4, 10, 2, 3, 3, 32, 3},
        ForwardCase{15, 20, 32, 3, 3, 4, 32, 2}, ForwardCase{1, 0, 9, 1, 1, 1, 1, 1},
        ForwardCase{2, 1, 17, 1, 7, 2, 48, 2}));

// ---------------------------------------------------------------------------------------------

struct GradientCase {
  int height, width;
};

class NetworkGradient : public ::testing::TestWithParam<GradientCase> {
 protected:
  void SetUp() override {
    c_ = tiny_config(GetParam().height, GetParam().width);
    net_ = std::make_unique<Network>(c_, 21);
    net_->parameters() = random_vector(net_->parameters().size(), 22, -0.5f, 0.5f);
    input_ = random_vector(input_size(c_, kBatch), 23);
    cond_ = random_vector(static_cast<size_t>(kBatch) * c_.cond_dim, 24);
    r_ = random_vector(output_size(c_, kBatch), 25);
    out_.resize(output_size(c_, kBatch));
  }
  double loss() {
    net_->forward(input_.data(), cond_.data(), kBatch, out_.data());
    return weighted_sum(out_, r_);
  }
  // Central difference of loss() in *v, with the float step actually taken.
  double central_difference(float* v) {
    const float saved = *v;
    const float plus = saved + kStep, minus = saved - kStep;
    *v = plus;
    const double lp = loss();
    *v = minus;
    const double lm = loss();
    *v = saved;
    return (lp - lm) / (static_cast<double>(plus) - minus);
  }

  // The tolerance. The network is float: one loss evaluation carries a rounding error of about
  // 1e-7 * sum |r_i out_i| ~ 1e-6, so the difference quotient carries ~1e-6 / (2 * 1e-2) =
  // 5e-5; the truncation error, h^2/6 times a third derivative (SiLU is smooth, the weights
  // O(1)), is of the same order. Hence |g - fd| <= 2e-3 |fd| + 2e-4 * scale, where scale is the
  // largest |fd| of the group (about 1 to 10 here): the absolute part, ~1e-3, is some 10 times
  // the noise (the largest error seen, as a fraction of the tolerance, is printed), and the
  // relative part catches any error of a few per mille on the larger entries. A gradient wrong
  // by 10% (g * 1.1) fails for every entry with |fd| > 2.1e-3 * scale, one wrong by 1% for
  // |fd| > 2.5e-2 * scale; the test asserts that the first covers at least 90% of the entries.
  static double tolerance(double fd, double scale) { return 2e-3 * std::fabs(fd) + 2e-4 * scale; }
  static void check_group(const std::vector<double>& g, const std::vector<double>& fd,
                          const char* what) {
    ASSERT_EQ(g.size(), fd.size());
    double scale = 0.0;
    for (const double v : fd)
      scale = std::max(scale, std::fabs(v));
    ASSERT_GT(scale, 1e-1) << what << ": the gradients are not all tiny";
    double worst = 0.0;
    size_t caught_10 = 0, caught_1 = 0;
    for (size_t i = 0; i < g.size(); ++i) {
      const double tol = tolerance(fd[i], scale);
      EXPECT_LE(std::fabs(g[i] - fd[i]), tol)
          << what << " " << i << ": backward " << g[i] << ", finite difference " << fd[i];
      worst = std::max(worst, std::fabs(g[i] - fd[i]) / tol);
      if (std::fabs(1.1 * g[i] - fd[i]) > tol) ++caught_10;
      if (std::fabs(1.01 * g[i] - fd[i]) > tol) ++caught_1;
    }
    std::printf(
        "  %s: %zu entries, gradient scale %.3g, worst error %.3f of the tolerance; g * 1.1 "
        "would fail %zu of them, g * 1.01 %zu\n",
        what, g.size(), scale, worst, caught_10, caught_1);
    EXPECT_GE(caught_10 * 10, g.size() * 9) << what << ": the tolerance catches a 10% error";
  }

  static constexpr int kBatch = 2;
  static constexpr float kStep = 1e-2f;
  NetworkConfig c_;
  std::unique_ptr<Network> net_;
  std::vector<float> input_, cond_, r_, out_;
};

TEST_P(NetworkGradient, MatchesFiniteDifferencesForEveryParameter) {
  net_->zero_grad();
  loss();
  net_->backward(r_.data());
  const std::vector<double> g(net_->gradients().begin(), net_->gradients().end());
  std::vector<double> fd(g.size());
  for (size_t i = 0; i < fd.size(); ++i)
    fd[i] = central_difference(&net_->parameters()[i]);
  check_group(g, fd, "parameter");
}

TEST_P(NetworkGradient, InputGradientMatchesFiniteDifferences) {
  loss();
  std::vector<float> grad_input(input_.size(), 123.0f);  // overwritten, not accumulated
  net_->backward(r_.data(), grad_input.data());
  const std::vector<double> g(grad_input.begin(), grad_input.end());
  std::vector<double> fd(g.size());
  for (size_t i = 0; i < fd.size(); ++i)
    fd[i] = central_difference(&input_[i]);
  check_group(g, fd, "input");
}

TEST_P(NetworkGradient, BackwardAccumulatesAndZeroGradClears) {
  net_->zero_grad();
  loss();
  net_->backward(r_.data());
  const std::vector<float> once = net_->gradients();
  std::vector<float> grad_input1(input_.size()), grad_input2(input_.size());
  net_->backward(r_.data(), grad_input1.data());  // the same forward, backpropagated again
  net_->backward(r_.data(), grad_input2.data());
  const std::vector<float>& thrice = net_->gradients();
  double max_abs = 0.0;
  for (const float v : once)
    max_abs = std::max(max_abs, std::fabs(double{v}));
  ASSERT_GT(max_abs, 0.0);
  for (size_t i = 0; i < once.size(); ++i) {
    // Three times the same contributions, summed in float (per-sample sums are added one by one
    // to the running total, so not bit for bit 3 * once).
    ASSERT_NEAR(thrice[i], 3.0 * once[i], 1e-6 * max_abs) << "parameter " << i;
  }
  for (size_t i = 0; i < grad_input1.size(); ++i)
    ASSERT_EQ(grad_input1[i], grad_input2[i]);
  net_->zero_grad();
  for (const float v : net_->gradients())
    ASSERT_EQ(v, 0.0f);
}

INSTANTIATE_TEST_SUITE_P(NetworkWidths, NetworkGradient,
                         ::testing::Values(GradientCase{5, 6}, GradientCase{2, 16},
                                           GradientCase{2, 32}));

// ---------------------------------------------------------------------------------------------

// A few training steps of one network on its own data; returns the outputs of every step and the
// final parameters.
std::vector<float> train_a_little(uint32_t seed, int width = 32) {
  NetworkConfig c;
  c.in_channels = 5;
  c.cond_dim = 6;
  c.hidden = 12;
  c.hidden_layers = 2;
  c.out_channels = 3;
  c.height = 8;
  c.width = width;
  const int batch = 3;
  Network net(c, seed);
  AdamW opt(net.parameters().size(), 1e-3f);
  const std::vector<float> input = random_vector(input_size(c, batch), seed + 1);
  const std::vector<float> cond = random_vector(static_cast<size_t>(batch) * c.cond_dim, seed + 2);
  const std::vector<float> target = random_vector(output_size(c, batch), seed + 3);
  std::vector<float> out(target.size()), grad(target.size()), record;
  for (int step = 0; step < 4; ++step) {
    net.forward(input.data(), cond.data(), batch, out.data());
    record.insert(record.end(), out.begin(), out.end());
    for (size_t i = 0; i < out.size(); ++i)
      grad[i] = 2.0f * (out[i] - target[i]) / out.size();
    net.zero_grad();
    net.backward(grad.data());
    lol_trainer::clip_grad_norm(net.gradients(), 1.0f);
    opt.step(net.parameters(), net.gradients());
  }
  record.insert(record.end(), net.parameters().begin(), net.parameters().end());
  return record;
}

TEST(NetworkDeterminism, SameSeedSameParametersAndOutputsBitwise) {
  for (const int width : {6, 32}) {
    const NetworkConfig c = tiny_config(4, width);
    Network a(c, 5), b(c, 5), other(c, 6);
    ASSERT_EQ(a.parameters(), b.parameters());
    EXPECT_NE(a.parameters(), other.parameters());
    const std::vector<float> input = random_vector(input_size(c, 3), 1);
    const std::vector<float> cond = random_vector(3 * static_cast<size_t>(c.cond_dim), 2);
    std::vector<float> oa(output_size(c, 3)), ob(oa.size()), oa2(oa.size());
    a.forward(input.data(), cond.data(), 3, oa.data());
    b.forward(input.data(), cond.data(), 3, ob.data());
    a.forward(input.data(), cond.data(), 3, oa2.data());
    EXPECT_EQ(oa, ob);
    EXPECT_EQ(oa, oa2);
  }
  EXPECT_EQ(train_a_little(3), train_a_little(3));
  EXPECT_EQ(train_a_little(3, 6), train_a_little(3, 6));
}

TEST(NetworkDeterminism, TwoThreadsGiveTheSameResultsAsSerial) {
  for (const int width : {32, 6}) {  // the SIMD kernels, then Eigen's GEMM
    const std::vector<float> serial_a = train_a_little(31, width);
    const std::vector<float> serial_b = train_a_little(32, width);
    ASSERT_NE(serial_a, serial_b);
    std::vector<float> threaded_a, threaded_b;
    std::thread ta([&] { threaded_a = train_a_little(31, width); });
    std::thread tb([&] { threaded_b = train_a_little(32, width); });
    ta.join();
    tb.join();
    EXPECT_EQ(threaded_a, serial_a) << "width " << width;
    EXPECT_EQ(threaded_b, serial_b) << "width " << width;
  }
}

// ---------------------------------------------------------------------------------------------

TEST(AdamW, MatchesHandComputedUpdates) {
  const double lr = 0.1, wd = 0.05, b1 = 0.8, b2 = 0.9, eps = 1e-3;
  AdamW opt(3, static_cast<float>(lr), static_cast<float>(wd), static_cast<float>(b1),
            static_cast<float>(b2), static_cast<float>(eps));
  std::vector<float> p = {1.0f, -2.0f, 0.5f};
  double ep[3] = {1.0, -2.0, 0.5}, m[3] = {0, 0, 0}, v[3] = {0, 0, 0};
  // The third gradient is zero at first: weight decay still shrinks that parameter.
  const float grads[3][3] = {{0.3f, -1.0f, 0.0f}, {-0.2f, 0.5f, 2.0f}, {0.1f, 0.0f, -0.7f}};
  for (int t = 1; t <= 3; ++t) {
    const std::vector<float> g(grads[t - 1], grads[t - 1] + 3);
    opt.step(p, g);
    for (int i = 0; i < 3; ++i) {
      ep[i] -= lr * wd * ep[i];  // decoupled weight decay first, as torch.optim.AdamW
      m[i] = b1 * m[i] + (1 - b1) * g[i];
      v[i] = b2 * v[i] + (1 - b2) * g[i] * g[i];
      const double m_hat = m[i] / (1 - std::pow(b1, t)), v_hat = v[i] / (1 - std::pow(b2, t));
      ep[i] -= lr * m_hat / (std::sqrt(v_hat) + eps);
      EXPECT_NEAR(p[i], ep[i], 2e-6) << "step " << t << ", parameter " << i;
    }
  }
  // Step 1 by hand for parameter 0: decay 1 -> 0.995; m_hat = 0.3, v_hat = 0.09, so the step
  // is 0.1 * 0.3 / (0.3 + 1e-3).
  AdamW first(1, 0.1f, 0.05f, 0.8f, 0.9f, 1e-3f);
  std::vector<float> q = {1.0f};
  first.step(q, {0.3f});
  EXPECT_NEAR(q[0], 0.995 - 0.1 * 0.3 / 0.301, 1e-6);
  // The zero-gradient parameter after step 1: only the decay.
  AdamW decay_only(1, 0.1f, 0.05f);
  std::vector<float> d = {0.5f};
  decay_only.step(d, {0.0f});
  EXPECT_NEAR(d[0], 0.5 * (1 - 0.1 * 0.05), 1e-7);
}

TEST(AdamW, RejectsMismatchedSizes) {
  AdamW opt(3);
  std::vector<float> p(3), g(2);
  EXPECT_THROW(opt.step(p, g), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------

TEST(ClipGradNorm, ReturnsTheNormAndScalesOnlyAboveTheMax) {
  std::vector<float> g = {3.0f, -4.0f, 0.0f};
  EXPECT_FLOAT_EQ(lol_trainer::clip_grad_norm(g, 10.0f), 5.0f);
  EXPECT_EQ(g, (std::vector<float>{3.0f, -4.0f, 0.0f}));
  EXPECT_FLOAT_EQ(lol_trainer::clip_grad_norm(g, 5.0f), 5.0f);  // at the max: unchanged
  EXPECT_EQ(g, (std::vector<float>{3.0f, -4.0f, 0.0f}));
  EXPECT_FLOAT_EQ(lol_trainer::clip_grad_norm(g, 1.0f), 5.0f);  // the norm before scaling
  EXPECT_FLOAT_EQ(g[0], 0.6f);
  EXPECT_FLOAT_EQ(g[1], -0.8f);
  EXPECT_EQ(g[2], 0.0f);
  EXPECT_NEAR(lol_trainer::clip_grad_norm(g, 1.0f), 1.0f, 1e-6);
  std::vector<float> empty;
  EXPECT_EQ(lol_trainer::clip_grad_norm(empty, 1.0f), 0.0f);
}

TEST(ClipGradNorm, AccumulatesInDouble) {
  // 2^22 squares of 0.1f: a float running sum would drift by far more than 1e-6.
  std::vector<float> g(size_t{1} << 22, 0.1f);
  const double expected = std::sqrt(static_cast<double>(g.size())) * 0.1f;
  EXPECT_NEAR(lol_trainer::clip_grad_norm(g, 1e9f), expected, 1e-6 * expected);
}

// ---------------------------------------------------------------------------------------------

struct OverfitCase {
  int height, width, batch;
};
class NetworkTraining : public ::testing::TestWithParam<OverfitCase> {};

TEST_P(NetworkTraining, TinyNetworkOverfitsARandomTarget) {
  NetworkConfig c = tiny_config(GetParam().height, GetParam().width);
  c.hidden = 8;
  const int batch = GetParam().batch;
  Network net(c, 41);
  AdamW opt(net.parameters().size(), 1e-2f, 0.0f);
  const std::vector<float> input = random_vector(input_size(c, batch), 42);
  const std::vector<float> cond = random_vector(static_cast<size_t>(batch) * c.cond_dim, 43);
  const std::vector<float> target = random_vector(output_size(c, batch), 44);
  std::vector<float> out(target.size()), grad(target.size());
  double first = 0.0, last = 0.0;
  for (int step = 0; step < 300; ++step) {
    net.forward(input.data(), cond.data(), batch, out.data());
    double loss = 0.0;
    for (size_t i = 0; i < out.size(); ++i) {
      const double d = static_cast<double>(out[i]) - target[i];
      loss += d * d / out.size();
      grad[i] = static_cast<float>(2.0 * d / out.size());
    }
    if (step == 0) first = loss;
    last = loss;
    net.zero_grad();
    net.backward(grad.data());
    opt.step(net.parameters(), net.gradients());
  }
  std::printf("  MSE %.4f -> %.5f after 300 AdamW steps\n", first, last);
  EXPECT_LT(last, first / 10.0);
}

INSTANTIATE_TEST_SUITE_P(NetworkWidths, NetworkTraining,
                         ::testing::Values(OverfitCase{8, 8, 4}, OverfitCase{4, 32, 2}));

// ---------------------------------------------------------------------------------------------

// The trainer's step: batch 32 at (15 in, 32 hidden, 3 layers, 3 out, 32x32), one core. Prints,
// asserts nothing about the time.
TEST(NetworkTiming, ForwardBackwardBatch32) {
  const NetworkConfig c;
  const int batch = 32;
  Network net(c, 1);
  const std::vector<float> input = random_vector(input_size(c, batch), 1);
  const std::vector<float> cond = random_vector(static_cast<size_t>(batch) * c.cond_dim, 2);
  const std::vector<float> grad = random_vector(output_size(c, batch), 3);
  std::vector<float> out(grad.size());
  double best_forward = 1e30, best_total = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    net.forward(input.data(), cond.data(), batch, out.data());
    const auto t1 = std::chrono::steady_clock::now();
    net.backward(grad.data());
    const auto t2 = std::chrono::steady_clock::now();
    best_forward =
        std::min(best_forward, std::chrono::duration<double, std::milli>(t1 - t0).count());
    best_total = std::min(best_total, std::chrono::duration<double, std::milli>(t2 - t0).count());
  }
  std::printf("  SIMD target %s: forward %.1f ms, forward + backward %.1f ms (best of 5)\n",
              lol::simd_target(), best_forward, best_total);
  for (const float v : out)
    ASSERT_TRUE(std::isfinite(v));
}

}  // namespace
