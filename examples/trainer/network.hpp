// The denoiser's network F: a small convolutional network written with Eigen (3x3 convolutions
// as im2col + GEMM), with its backward pass by hand, and AdamW. See network.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lol_trainer {

struct NetworkConfig {
  int in_channels = 15;   // c_in * x_noisy (3) stacked with 4 previous frames / sigma_data (12)
  int cond_dim = 20;      // the conditioning vector: noise and action embeddings
  int hidden = 32;        // channels of every hidden layer
  int hidden_layers = 3;  // 3x3 conv + conditioning bias + SiLU, this many times
  int out_channels = 3;
  int height = 32, width = 32;
};

// F(input, cond): input (B, in_channels, H, W) NCHW, cond (B, cond_dim), output
// (B, out_channels, H, W). Every hidden layer adds a per-channel bias computed from cond by a
// linear map (how the noise level and the actions enter).
class Network {
 public:
  Network(const NetworkConfig& config, uint32_t seed);

  const NetworkConfig& config() const { return config_; }
  // All parameters in one flat array (weights and biases of every layer), and their gradients.
  std::vector<float>& parameters() { return params_; }
  const std::vector<float>& parameters() const { return params_; }
  std::vector<float>& gradients() { return grads_; }
  void zero_grad();

  // Computes the output and keeps what backward() needs.
  void forward(const float* input, const float* cond, int batch, float* output);
  // Accumulates dLoss/dparameters into gradients() for the last forward() call, given
  // grad_output = dLoss/doutput (same shape as the output). grad_input may be null.
  void backward(const float* grad_output, float* grad_input = nullptr);

 private:
  NetworkConfig config_;
  std::vector<float> params_, grads_;
  struct Cache;
  std::vector<float> cache_;  // activations of the last forward (implementation-defined layout)
  int batch_ = 0;
};

// Scales grads so that their L2 norm is at most max_norm; returns the norm before scaling.
float clip_grad_norm(std::vector<float>& grads, float max_norm);

class AdamW {
 public:
  AdamW(size_t parameters, float lr = 1e-4f, float weight_decay = 1e-2f, float beta1 = 0.9f,
        float beta2 = 0.999f, float eps = 1e-8f);
  void step(std::vector<float>& params, const std::vector<float>& grads);

 private:
  float lr_, weight_decay_, beta1_, beta2_, eps_;
  std::vector<float> m_, v_;
  int64_t t_ = 0;
};

}  // namespace lol_trainer
