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
  // Where one layer's parameters start in params_ (the layout is documented in network.cpp).
  struct Layer {
    int cin = 0, cout = 0;
    size_t weight = 0, bias = 0;            // conv weight (cout, cin, 3, 3) and bias (cout)
    size_t cond_weight = 0, cond_bias = 0;  // hidden layers only: (cout, cond_dim) and (cout)
  };
  void resize_buffers(int batch);
  // One 3x3 convolution of one sample, out (m, H*W) = W (m, cin*9) * im2col(x) + bias.
  void conv(const float* weight, const float* packed, const float* bias, int m, int cin,
            const float* x, float* out);
  // grad_x (cin, H*W) = the input gradient of that convolution given grad_out (m, H*W).
  void conv_input_grad(const float* weight, const float* packed, int m, int cin,
                       const float* grad_out, float* grad_x);
  // The weight gradient of that convolution, summed over samples: begin, add every sample, end
  // (which adds the sum to grad_weight).
  void conv_weight_grad_begin(int m, int cin);
  void conv_weight_grad_add(int m, int cin, const float* grad_out, const float* x,
                            float* grad_weight);
  void conv_weight_grad_end(int m, int cin, float* grad_weight);

  NetworkConfig config_;
  std::vector<float> params_, grads_;
  std::vector<Layer> layers_;  // the hidden layers, then the output convolution
  int kernel_ = 0;             // which convolution code runs: Eigen im2col + GEMM, AVX2, AVX-512
  // What backward() needs from the last forward(): a copy of the input and of cond, then for
  // every hidden layer its activations SiLU(z) and sigmoid(z), each (B, hidden, H, W).
  std::vector<float> cache_;
  // Scratch, reused across calls (sized on the first call with a given batch size):
  // the gradients of every sample at the layer being backpropagated, (B, hidden, H, W) each;
  std::vector<float> grad_z_, grad_x_;
  // Eigen path: one sample's im2col matrix and its gradient, (cin*9, H*W);
  std::vector<float> col_, grad_col_;
  // SIMD path: a zero-bordered copy of one sample's input (cin, H+2, W+2), the packed weights
  // of every layer and of the transposed convolution, and the weight gradient's vector sums;
  std::vector<float> padded_, packed_, packed_transposed_, weight_grad_sums_;
  std::vector<float> channel_;  // a per-channel vector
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
