// EDM preconditioning, training noise and the Euler sampler exactly as DIAMOND does them, and the
// denoiser D = c_skip x_noisy + c_out F around the network (see edm.cpp).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "network.hpp"

namespace lol_trainer {

inline constexpr int kHistory = 4;  // conditioning frames and actions

struct EdmConfig {
  float sigma_data = 0.5f;
  float sigma_offset = 0.3f;  // offset noise: sigma_eff = sqrt(sigma^2 + sigma_offset^2)
  float log_sigma_mean = -0.4f, log_sigma_std = 1.2f;  // training: sigma = exp(N(mean, std^2))
  float sigma_min = 2e-3f, sigma_max = 20.0f;          // ... clipped to [min, max]
};

struct Preconditioners {
  float c_in, c_skip, c_out, c_noise;
};

// c_in = 1/sqrt(s^2 + sd^2), c_skip = sd^2/(s^2 + sd^2), c_out = s sd/sqrt(s^2 + sd^2),
// c_noise = ln(s)/4, with s = sigma_eff = sqrt(sigma^2 + sigma_offset^2).
Preconditioners precondition(const EdmConfig& config, float sigma);

// A training noise level.
float sample_sigma(const EdmConfig& config, std::mt19937& rng);

// The Karras et al. schedule DIAMOND samples with: steps levels from sigma_max down to sigma_min,
// sigma_i = (max^(1/rho) + i/(steps-1) (min^(1/rho) - max^(1/rho)))^rho, then a final 0.
std::vector<float> karras_sigmas(int steps, float sigma_min, float sigma_max, float rho);

struct SamplerConfig {
  int steps = 3;  // NFE
  float sigma_min = 2e-3f, sigma_max = 5.0f, rho = 7.0f;
};

// The network conditioning vector of one sample: Fourier features of c_noise and the one-hot
// actions of the kHistory previous steps. Its size is kCondDim.
inline constexpr int kNoiseFeatures = 8;
inline constexpr int kCondDim = kNoiseFeatures + kHistory * 3;
void conditioning(float c_noise, const int* actions, float* cond);

// D(x_noisy; sigma, history, actions) on a batch. Frames are (3, size, size); history is
// (B, kHistory, 3, size, size), oldest first; actions (B, kHistory).
class Denoiser {
 public:
  Denoiser(const EdmConfig& edm, int size, int hidden, int hidden_layers, uint32_t seed);

  Network& network() { return network_; }
  const EdmConfig& edm() const { return edm_; }
  int size() const { return size_; }

  // F's output for the batch (kept for backward), and the preconditioners used per sample.
  // x_hat (optional) receives c_skip x_noisy + c_out F.
  void forward(const float* x_noisy, const float* sigma, const float* history, const int* actions,
               int batch, float* f_out, float* x_hat);
  // Backpropagates dLoss/dF (B, 3, size, size) into the network's gradients.
  void backward(const float* grad_f) { network_.backward(grad_f); }
  const std::vector<Preconditioners>& preconditioners() const { return pre_; }

  // One sample of the next frame by DIAMOND's Euler sampler, from noise of std 1.
  void sample(const SamplerConfig& sampler, const float* history, const int* actions, int batch,
              std::mt19937& rng, float* next);

 private:
  EdmConfig edm_;
  int size_;
  Network network_;
  std::vector<Preconditioners> pre_;
  std::vector<float> input_, cond_, f_;
};

}  // namespace lol_trainer
