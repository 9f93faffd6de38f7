// Grey-scale dilation Dilate_r and its vector-Jacobian product (DESIGN.md, "Operators").
//
// out[i, j] = max { a[i', j'] : |i' - i| <= r, |j' - j| <= r, (i', j') inside the plane }, per
// (H, W) plane. r = 0 is the identity; r >= max(H, W) gives the plane's maximum everywhere.
// The cost does not grow with r (separable; a direct path for small r, van Herk / Gil-Werman
// beyond). The gradient of each window goes to its arg-max; among equal maxima, to the smallest
// (row, column) in lexicographic order, so results are deterministic.
#pragma once

#include <cstdint>

#include "lol/export.h"
#include "lol/types.hpp"

namespace lol {

// a and out: shape.batch * channels * height * width floats in shape.layout; radius >= 0.
// num_threads: 0 = all cores, 1 = the calling thread. `a` is not checked for NaN/Inf.
LOL_API void dilate(const Shape& shape, const float* a, int32_t radius, float* out,
                    int32_t num_threads = 0);

// grad_a = (dDilate_r/da)^T grad_out, routed to each window's arg-max. All three have `shape`.
// Sums run in a fixed order (docs/loss.md, "Dilate_r"), so results are the same bits for every
// thread count and SIMD target.
LOL_API void dilate_backward(const Shape& shape, const float* a, int32_t radius,
                             const float* grad_out, float* grad_a, int32_t num_threads = 0);

}  // namespace lol
