// The static-source mask M (DESIGN.md, "Data-driven estimators"): down-weights pixels where
// boundaries appear or vanish with no causal source nearby (HUD digits, spawn points, flicker).
//
// Per pixel p the estimator counts, over the transitions added:
//   e[p]    transitions where p is an edge of prev or of next (in any channel)
//   v[p]    transitions where p is a violation at the reference radius r_ref: p in supp E(next)
//           farther than r_ref from supp E(prev), or p in supp E(prev) farther than r_ref from
//           supp E(next) (chessboard distance, any channel)
// and finalize() gives, with rho = v / e:
//   M[p] = 1                                                          if e[p] < min_count
//   M[p] = clamp(1 - (rho - rate_lo) / (rate_hi - rate_lo), min_value, 1)   otherwise.
// With reference_radius = -1, r_ref is chosen at finalize as the reference_quantile of the
// per-transition exact radii (computed without a mask), in a single pass
// over the data: each pixel keeps a histogram of its violation distances up to kMaskDistanceCap.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "lol/export.h"
#include "lol/light_cone.hpp"
#include "lol/types.hpp"

namespace lol {

struct MaskOptions {
  int32_t reference_radius = -1;    // r_ref >= 0, or -1: chosen at finalize from the data
  float reference_quantile = 0.9f;  // (0, 1]: quantile of the per-transition radii for r_ref = -1
  float rate_lo = 0.02f;            // rho at or below which M = 1
  float rate_hi = 0.15f;            // rho at or above which M = min_value; > rate_lo
  float min_value = 0.0f;           // m_min in [0, 1]
  int64_t min_count = 8;            // pixels with fewer edge events keep M = 1; >= 0
};

// With reference_radius = -1 the chosen r_ref is at most this (DIAMOND's radii are 1..8).
inline constexpr int32_t kMaskDistanceCap = 32;

class LOL_API MaskEstimator {
 public:
  MaskEstimator(const MaskOptions& options, int64_t height, int64_t width);
  ~MaskEstimator();
  // A moved-from estimator may be assigned to or destroyed; any other call throws lol::Error.
  MaskEstimator(MaskEstimator&&) noexcept;
  MaskEstimator& operator=(MaskEstimator&&) noexcept;
  MaskEstimator(const MaskEstimator&);
  MaskEstimator& operator=(const MaskEstimator&);

  // B transitions prev[b] -> next[b] of `shape` (height and width those of the estimator).
  void add(const Options& options, const Shape& shape, const float* prev, const float* next);
  // Adds the other's counts; both must have the same size and options.
  void merge(const MaskEstimator& other);
  // The versioned binary form: magic, version, sizes, options, counts, checksum.
  std::vector<uint8_t> save() const;
  static MaskEstimator load(const void* buffer, size_t size);
  // M (height * width) and the reference radius used.
  std::vector<float> finalize(int32_t* reference_radius = nullptr) const;

  int64_t height() const;
  int64_t width() const;
  int64_t transitions() const;
  const MaskOptions& options() const;

 private:
  struct State;
  explicit MaskEstimator(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace lol
