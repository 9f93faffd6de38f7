#include "edm.hpp"

#include <cmath>

namespace lol_trainer {

Preconditioners precondition(const EdmConfig& c, float sigma) {
  const double s = std::sqrt(static_cast<double>(sigma) * sigma +
                             static_cast<double>(c.sigma_offset) * c.sigma_offset);
  const double sd = c.sigma_data, total = s * s + sd * sd;
  Preconditioners p;
  p.c_in = static_cast<float>(1.0 / std::sqrt(total));
  p.c_skip = static_cast<float>(sd * sd / total);
  p.c_out = static_cast<float>(s * sd / std::sqrt(total));
  p.c_noise = static_cast<float>(std::log(s) / 4.0);
  return p;
}

float sample_sigma(const EdmConfig& c, std::mt19937& rng) {
  std::normal_distribution<float> log_sigma(c.log_sigma_mean, c.log_sigma_std);
  const float sigma = std::exp(log_sigma(rng));
  return sigma < c.sigma_min ? c.sigma_min : (sigma > c.sigma_max ? c.sigma_max : sigma);
}

std::vector<float> karras_sigmas(int steps, float sigma_min, float sigma_max, float rho) {
  std::vector<float> sigmas;
  const double lo = std::pow(static_cast<double>(sigma_min), 1.0 / rho);
  const double hi = std::pow(static_cast<double>(sigma_max), 1.0 / rho);
  for (int i = 0; i < steps; ++i) {
    const double t = steps > 1 ? static_cast<double>(i) / (steps - 1) : 0.0;
    sigmas.push_back(static_cast<float>(std::pow(hi + t * (lo - hi), static_cast<double>(rho))));
  }
  sigmas.push_back(0.0f);
  return sigmas;
}

void conditioning(float c_noise, const int* actions, float* cond) {
  // Fourier features of c_noise (in about [-1.5, 0.8]) at four frequencies.
  for (int k = 0; k < kNoiseFeatures / 2; ++k) {
    const double angle = 3.14159265358979 * std::ldexp(1.0, k) * c_noise;
    cond[2 * k] = static_cast<float>(std::cos(angle));
    cond[2 * k + 1] = static_cast<float>(std::sin(angle));
  }
  for (int h = 0; h < kHistory; ++h) {
    for (int a = 0; a < 3; ++a)
      cond[kNoiseFeatures + 3 * h + a] = actions[h] == a ? 1.0f : 0.0f;
  }
}

namespace {
NetworkConfig network_config(int size, int hidden, int hidden_layers) {
  NetworkConfig n;
  n.in_channels = 3 + 3 * kHistory;
  n.cond_dim = kCondDim;
  n.hidden = hidden;
  n.hidden_layers = hidden_layers;
  n.out_channels = 3;
  n.height = n.width = size;
  return n;
}
}  // namespace

Denoiser::Denoiser(const EdmConfig& edm, int size, int hidden, int hidden_layers, uint32_t seed)
    : edm_(edm), size_(size), network_(network_config(size, hidden, hidden_layers), seed) {}

void Denoiser::forward(const float* x_noisy, const float* sigma, const float* history,
                       const int* actions, int batch, float* f_out, float* x_hat) {
  const int64_t plane = static_cast<int64_t>(size_) * size_, frame = 3 * plane;
  const int64_t in_channels = 3 + 3 * kHistory;
  input_.resize(static_cast<size_t>(batch * in_channels * plane));
  cond_.resize(static_cast<size_t>(batch * kCondDim));
  pre_.resize(static_cast<size_t>(batch));
  for (int b = 0; b < batch; ++b) {
    const Preconditioners p = precondition(edm_, sigma[b]);
    pre_[static_cast<size_t>(b)] = p;
    float* in = input_.data() + b * in_channels * plane;
    const float* x = x_noisy + b * frame;
    for (int64_t k = 0; k < frame; ++k)
      in[k] = p.c_in * x[k];
    const float* hist = history + b * kHistory * frame;
    const float inv_sd = 1.0f / edm_.sigma_data;
    for (int64_t k = 0; k < kHistory * frame; ++k)
      in[frame + k] = hist[k] * inv_sd;
    conditioning(p.c_noise, actions + b * kHistory, cond_.data() + b * kCondDim);
  }
  network_.forward(input_.data(), cond_.data(), batch, f_out);
  if (x_hat) {
    for (int b = 0; b < batch; ++b) {
      const Preconditioners& p = pre_[static_cast<size_t>(b)];
      for (int64_t k = 0; k < frame; ++k) {
        x_hat[b * frame + k] = p.c_skip * x_noisy[b * frame + k] + p.c_out * f_out[b * frame + k];
      }
    }
  }
}

void Denoiser::sample(const SamplerConfig& s, const float* history, const int* actions, int batch,
                      std::mt19937& rng, float* next) {
  const int64_t frame = 3 * static_cast<int64_t>(size_) * size_, n = batch * frame;
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int64_t k = 0; k < n; ++k)
    next[k] = normal(rng);  // DIAMOND starts from std-1 noise
  const std::vector<float> sigmas = karras_sigmas(s.steps, s.sigma_min, s.sigma_max, s.rho);
  f_.resize(static_cast<size_t>(n));
  std::vector<float> denoised(static_cast<size_t>(n)), level(static_cast<size_t>(batch));
  for (size_t i = 0; i + 1 < sigmas.size(); ++i) {
    for (float& l : level)
      l = sigmas[i];
    forward(next, level.data(), history, actions, batch, f_.data(), denoised.data());
    // Euler: x += (x - D(x)) / sigma * (sigma_next - sigma).
    const float step = (sigmas[i + 1] - sigmas[i]) / sigmas[i];
    for (int64_t k = 0; k < n; ++k)
      next[k] += (next[k] - denoised[k]) * step;
  }
}

}  // namespace lol_trainer
