#include "transition.hpp"

#include <algorithm>
#include <cmath>

namespace lol::detail {

int64_t quantile_rank(double q, int64_t total) noexcept {
  // ceil(q n), forgiving q's float rounding: 0.3f * 10 is 3.0000001, and means the 3rd. A float
  // holds q to within 2^-24 of itself, so q n is forgiven twice that, but never half a rank or
  // more: q = 1 is the n-th whatever n (a forgiveness of 1e-6 q n was a whole rank from n = 10^6).
  const double exact = q * static_cast<double>(total);
  const double slack = std::min(exact * 0x1p-23, 0.5);
  const auto rank = static_cast<int64_t>(std::ceil(exact - slack));
  return rank < 1 ? 1 : (rank > total ? total : rank);
}

int32_t quantile_distance(const kernels::KernelTable& k, const float* target,
                          const int32_t* distance, const float* mask, float mask_threshold,
                          int64_t n, int32_t cap, double q, int64_t* counts) noexcept {
  // The exact maximum: a branch-free pass (no counting), 0 when there is no target.
  if (q >= 1.0) return k.max_distance(target, distance, mask, mask_threshold, n);
  for (int32_t r = 0; r <= cap; ++r)
    counts[r] = 0;
  int64_t total = 0;
  for (int64_t p = 0; p < n; ++p) {
    if (!(target[p] > 0.0f) || (mask && !(mask[p] >= mask_threshold))) continue;
    ++counts[distance[p]];
    ++total;
  }
  if (total == 0) return 0;
  const int64_t needed = quantile_rank(q, total);
  int64_t seen = 0;
  for (int32_t r = 0; r <= cap; ++r) {
    seen += counts[r];
    if (seen >= needed) return r;
  }
  return cap;
}

TransitionPlane::TransitionPlane(float* block, int64_t h, int64_t w) {
  const int64_t n = h * w;
  e_prev = block;
  e_next = e_prev + n;
  copy_prev_ = e_next + n;
  copy_next_ = copy_prev_ + n;
  to_prev = reinterpret_cast<int32_t*>(copy_next_ + n);
  to_next = to_prev + n;
  scratch_ = reinterpret_cast<float*>(to_next + n);
}

void TransitionPlane::compute(const kernels::KernelTable& k, const kernels::EdgeParams& params,
                              const Planes& planes, const float* prev, const float* next,
                              int64_t item, int32_t cap, bool want_to_prev,
                              bool want_to_next) noexcept {
  const int64_t h = planes.height, w = planes.width;
  k.edges(params, planes.read(prev, item, copy_prev_), h, w, e_prev, nullptr, nullptr, scratch_);
  k.edges(params, planes.read(next, item, copy_next_), h, w, e_next, nullptr, nullptr, scratch_);
  if (want_to_prev) k.chessboard_distance(e_prev, h, w, cap, to_prev);
  if (want_to_next) k.chessboard_distance(e_next, h, w, cap, to_next);
}

}  // namespace lol::detail
