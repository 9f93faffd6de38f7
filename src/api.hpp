// The implementations behind the C++ API (lol/*.hpp) and the C ABI (bindings/c): each takes the
// name of the entry point that called it, for its error messages, and throws lol::Error.
#pragma once

#include <cstdint>

#include "kernels/kernel_table.hpp"
#include "lol/light_cone.hpp"
#include "lol/loss.hpp"
#include "lol/types.hpp"

namespace lol::detail {

kernels::EdgeParams edge_params(const Options& options) noexcept;

void edges(const char* api, const Options& options, const Shape& shape, const float* x,
           float* edges);
void edges_backward(const char* api, const Options& options, const Shape& shape, const float* x,
                    const float* grad_edges, float* grad_x);
void dilate(const char* api, const Shape& shape, const float* a, int32_t radius, float* out,
            int32_t num_threads);
void dilate_backward(const char* api, const Shape& shape, const float* a, int32_t radius,
                     const float* grad_out, float* grad_a, int32_t num_threads);
// loss_slot: where the caller will store L (checked for overlap with the other buffers), or null.
float loss(const char* api, const Options& options, const Shape& shape, const LossInputs& inputs,
           const LossOutputs& outputs, const float* loss_slot = nullptr);

void light_cone_radius(const char* api, const Options& options, const RadiusOptions& radius_options,
                       const Shape& shape, const float* prev, const float* next, const float* mask,
                       int32_t* radius);
void check_radius_options(const char* api, const RadiusOptions& options);
// Mask values in [0, 1] (and finite when `finite`); a null mask passes.
void check_mask_values(const char* api, const float* mask, int64_t n, bool finite);
// The cap of the radius: max_radius, or max(H, W) for -1.
int32_t radius_cap(const RadiusOptions& options, int64_t height, int64_t width);
}  // namespace lol::detail
