// The boundary extractor E(x) in [0, 1] and its vector-Jacobian product (DESIGN.md, "Operators").
//
// Per (H, W) plane, with replicate padding:
//   gx, gy = 3x3 Sobel responses (or central differences (x[j+1] - x[j-1]) / 2)
//   u = sqrt(gx^2 + gy^2) / g_full,   g_full = 4 (hi - lo) for Sobel, (hi - lo) / 2 for central
//   E = clamp((u - t) / (1 - t), 0, 1),   t = options.edge_threshold
// dE/dx is 0 wherever u <= t or u >= 1 (outside the ramp), so sqrt is never differentiated at 0.
#pragma once

#include "lol/export.h"
#include "lol/types.hpp"

namespace lol {

// x and edges: shape.batch * channels * height * width floats in shape.layout (index formulas in
// lol/types.hpp). Throws lol::Error on bad input, before writing anything.
LOL_API void edges(const Options& options, const Shape& shape, const float* x, float* edges);

// grad_x = (dE/dx)^T grad_edges. x, grad_edges and grad_x all have `shape`.
LOL_API void edges_backward(const Options& options, const Shape& shape, const float* x,
                            const float* grad_edges, float* grad_x);

}  // namespace lol
