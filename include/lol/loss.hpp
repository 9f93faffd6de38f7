// The Lieb-Robinson locality loss, value and gradient in one call (DESIGN.md, "The loss").
//
// Per sample b, with r = radius[b], P(v) = min(1, v / kappa), N = 1/(C*H*W) (mean) or 1 (sum):
//   emerge_b = N * sum_p E(pred)[p] * M[p] * (1 - P(Dilate_r(E(prev)))[p])
//   vanish_b = N * sum_p E(prev)[p] * M[p] * (1 - P(Dilate_r(E(pred)))[p])
//   w_b      = max(0, 1 - sigma_b / sigma_gate)                     (1 without sigma)
//   L        = lambda * (1/B) * sum_b w_b * (emerge_b + vanish_b)
// Gradient conventions at the kinks: dE/du = 0 at u = t and u = 1, P'(v) = 0 at v = kappa, and the
// dilation routes to the lexicographically first arg-max.
#pragma once

#include <cstdint>

#include "lol/export.h"
#include "lol/types.hpp"

namespace lol {

struct LossInputs {
  const float* pred = nullptr;      // predicted next frame, `shape` (B, C, H, W)
  const float* prev = nullptr;      // previous frame (data), `shape`
  const float* mask = nullptr;      // static mask M[i*W + j] in [0, 1], H*W; nullptr = all ones
  const int32_t* radius = nullptr;  // light-cone radius per sample, B entries >= 0
  const float* sigma = nullptr;     // noise level per sample, B entries >= 0; nullptr = w_b = 1
};

struct LossOutputs {
  float* emerge = nullptr;     // B entries: the unweighted emerge_b; nullptr = not wanted
  float* vanish = nullptr;     // B entries: the unweighted vanish_b; nullptr = not wanted
  float* grad_pred = nullptr;  // dL/dpred, `shape`; nullptr = the value alone (cheaper)
};

// Returns L and fills the requested outputs. Outputs must not overlap the inputs or each other.
// Results are bitwise identical for every options.num_threads. Throws lol::Error on bad input,
// before writing any output.
LOL_API float loss(const Options& options, const Shape& shape, const LossInputs& inputs,
                   const LossOutputs& outputs = {});

}  // namespace lol
