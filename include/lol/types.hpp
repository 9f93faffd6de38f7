// Shapes and options shared by every operator of lol (see ../shared/DESIGN.md, "Tensors").
#pragma once

#include <cstdint>

namespace lol {

// LOL_LAYOUT_NCHW / LOL_LAYOUT_NHWC of the C ABI.
enum class Layout : int32_t {
  nchw = 0,  // element (b, c, i, j) at ((b*C + c)*H + i)*W + j   (DIAMOND's)
  nhwc = 1,  // element (b, c, i, j) at ((b*H + i)*W + j)*C + c
};

// A float32 tensor (batch, channels, height, width), contiguous in `layout`. Every size > 0.
struct Shape {
  int64_t batch = 0;
  int64_t channels = 0;
  int64_t height = 0;
  int64_t width = 0;
  Layout layout = Layout::nchw;
};

enum class GradientOperator : int32_t {
  sobel = 0,    // 3x3 Sobel; a full-range step gives 4*(hi - lo)
  central = 1,  // (x[j+1] - x[j-1]) / 2; a full-range step gives (hi - lo) / 2
};

enum class Reduction : int32_t {
  mean = 0,  // N = 1/(C*H*W): lambda comparable across resolutions and with a mean-reduced MSE
  sum = 1,   // N = 1: the paper's L1 norm
};

// The options of the boundary extractor and the loss, with DESIGN.md's defaults.
struct Options {
  float value_lo = -1.0f;  // the frames' value range [lo, hi]: hi - lo in [1e-16, 1e16]
  float value_hi = 1.0f;
  GradientOperator gradient_operator = GradientOperator::sobel;
  float edge_threshold = 0.05f;  // dead zone t in [0, 1)
  float cone_sharpness = 1.0f;   // kappa in (0, 1]; P(v) = min(1, v / kappa)
  float sigma_gate = 1.0f;       // > 0; w_b = max(0, 1 - sigma_b / sigma_gate)
  float lambda = 0.01f;          // >= 0
  Reduction reduction = Reduction::mean;
  int32_t num_threads = 0;  // >= 0; 0 = all cores, 1 = the calling thread only
  // Reject NaN/Inf in the inputs (Status::nonfinite) and frame values beyond +-2^124, whose edge
  // responses overflow float (Status::invalid_argument).
  bool check_finite = true;
};

}  // namespace lol
