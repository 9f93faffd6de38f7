#include "transition.hpp"

#include <cmath>

namespace lol::detail {

void chessboard_distance(const float* e, int64_t h, int64_t w, int32_t cap,
                         int32_t* distance) noexcept {
  const int64_t n = h * w;
  for (int64_t p = 0; p < n; ++p)
    distance[p] = e[p] > 0.0f ? 0 : cap;
  // Every value stays <= cap, so min(d, neighbour + 1) needs no clamp (cap < INT32_MAX).
  auto min3_plus1 = [](const int32_t* row, int64_t j, int64_t width) {
    int32_t m = row[j];
    if (j > 0) m = row[j - 1] < m ? row[j - 1] : m;
    if (j + 1 < width) m = row[j + 1] < m ? row[j + 1] : m;
    return m + 1;
  };
  // Forward: the three neighbours above (independent across j: vectorisable), then the left one.
  for (int64_t i = 0; i < h; ++i) {
    int32_t* row = distance + i * w;
    if (i > 0) {
      const int32_t* up = row - w;
      row[0] = row[0] < min3_plus1(up, 0, w) ? row[0] : min3_plus1(up, 0, w);
      for (int64_t j = 1; j + 1 < w; ++j) {
        int32_t m = up[j - 1] < up[j] ? up[j - 1] : up[j];
        m = up[j + 1] < m ? up[j + 1] : m;
        row[j] = row[j] < m + 1 ? row[j] : m + 1;
      }
      if (w > 1)
        row[w - 1] = row[w - 1] < min3_plus1(up, w - 1, w) ? row[w - 1] : min3_plus1(up, w - 1, w);
    }
    for (int64_t j = 1; j < w; ++j)
      row[j] = row[j] < row[j - 1] + 1 ? row[j] : row[j - 1] + 1;
  }
  // Backward: the three neighbours below, then the right one.
  for (int64_t i = h - 1; i >= 0; --i) {
    int32_t* row = distance + i * w;
    if (i + 1 < h) {
      const int32_t* down = row + w;
      row[0] = row[0] < min3_plus1(down, 0, w) ? row[0] : min3_plus1(down, 0, w);
      for (int64_t j = 1; j + 1 < w; ++j) {
        int32_t m = down[j - 1] < down[j] ? down[j - 1] : down[j];
        m = down[j + 1] < m ? down[j + 1] : m;
        row[j] = row[j] < m + 1 ? row[j] : m + 1;
      }
      if (w > 1) {
        row[w - 1] =
            row[w - 1] < min3_plus1(down, w - 1, w) ? row[w - 1] : min3_plus1(down, w - 1, w);
      }
    }
    for (int64_t j = w - 2; j >= 0; --j)
      row[j] = row[j] < row[j + 1] + 1 ? row[j] : row[j + 1] + 1;
  }
}

int64_t quantile_rank(double q, int64_t total) noexcept {
  // ceil(q n), forgiving q's float rounding: 0.3f * 10 is 3.0000001, and means the 3rd.
  const double exact = q * static_cast<double>(total);
  const auto rank = static_cast<int64_t>(std::ceil(exact - 1e-6 * exact));
  return rank < 1 ? 1 : (rank > total ? total : rank);
}

int32_t quantile_distance(const float* target, const int32_t* distance, const float* mask,
                          float mask_threshold, int64_t n, int32_t cap, double q,
                          int64_t* counts) noexcept {
  if (q >= 1.0) {
    // The exact maximum: a branch-free pass (no counting), 0 when there is no target.
    int32_t largest = 0;
    if (mask) {
      for (int64_t p = 0; p < n; ++p) {
        const bool counted = target[p] > 0.0f && mask[p] >= mask_threshold;
        const int32_t d = counted ? distance[p] : 0;
        largest = d > largest ? d : largest;
      }
    } else {
      for (int64_t p = 0; p < n; ++p) {
        const int32_t d = target[p] > 0.0f ? distance[p] : 0;
        largest = d > largest ? d : largest;
      }
    }
    return largest;
  }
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
  if (want_to_prev) chessboard_distance(e_prev, h, w, cap, to_prev);
  if (want_to_next) chessboard_distance(e_next, h, w, cap, to_next);
}

}  // namespace lol::detail
