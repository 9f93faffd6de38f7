// What the estimators (light_cone.cpp, static_mask.cpp) compute for one (sample, channel) plane of
// a transition prev -> next: the edge maps of both frames (their supports are E > 0) and the
// chessboard distance from every pixel to each support (the kernel table's chessboard_distance:
// two raster passes over the 8-neighbourhood, exact for this metric, linear time).
#pragma once

#include <cstdint>

#include "kernels/kernel_table.hpp"
#include "planes.hpp"

namespace lol::detail {

// The ceil(q n)-th smallest of the distances at the n target pixels (target[p] > 0 and, with a
// mask, mask[p] >= mask_threshold); 0 when n = 0. Distances are <= cap; counts: cap + 1 entries.
// q = 1 (the exact maximum) is k's max_distance kernel.
int32_t quantile_distance(const kernels::KernelTable& k, const float* target,
                          const int32_t* distance, const float* mask, float mask_threshold,
                          int64_t n, int32_t cap, double q, int64_t* counts) noexcept;

// ceil(q * total) clamped to [1, total], forgiving q's float rounding (by under half a rank).
int64_t quantile_rank(double q, int64_t total) noexcept;

// One worker's buffers for one plane, carved from a workspace block of slots(h, w) 4-byte slots.
struct TransitionPlane {
  static int64_t slots(int64_t h, int64_t w) { return 6 * h * w + kernels::edges_scratch(w); }
  TransitionPlane(float* block, int64_t h, int64_t w);

  float *e_prev, *e_next;      // E(prev), E(next)
  int32_t *to_prev, *to_next;  // distances to supp E(prev), supp E(next)

  // Fills the edge maps, and the distances asked for, of plane `item` of the two tensors.
  void compute(const kernels::KernelTable& k, const kernels::EdgeParams& params,
               const Planes& planes, const float* prev, const float* next, int64_t item,
               int32_t cap, bool want_to_prev, bool want_to_next) noexcept;

 private:
  float *copy_prev_, *copy_next_, *scratch_;
};

}  // namespace lol::detail
