// The data-driven light-cone radius r_t (DESIGN.md, "Data-driven estimators") and a mergeable
// histogram of radii for the dataset radius.
//
// For a transition prev -> next (both data), per channel:
//   r = max over p in supp E(next), M[p] >= mask_threshold, of the chessboard distance from p to
//       supp E(prev)
// (the smallest r with supp E(next) within Dilate_r(supp E(prev)) on those pixels), computed
// exactly with one linear-time chessboard distance transform per plane; quantile q < 1 takes the
// ceil(q n)-th smallest of the n distances instead of the largest. The sample's r_t is the
// maximum over channels, capped at max_radius; an empty supp E(prev) facing a non-empty target
// gives the cap, an empty target gives 0. `symmetric` also requires the vanish direction
// (supp E(prev) within Dilate_r(supp E(next))).
#pragma once

#include <cstdint>
#include <map>

#include "lol/export.h"
#include "lol/types.hpp"

namespace lol {

struct RadiusOptions {
  float quantile = 1.0f;        // q in (0, 1]: 1 = the exact maximum
  float mask_threshold = 0.5f;  // pixels with M >= this are constrained; in [0, 1]
  bool symmetric = false;       // also require the vanish-direction inclusion
  int32_t max_radius = -1;      // the cap, >= 0; -1 = max(H, W)
};

// prev, next: `shape`; mask: H*W in [0, 1] or nullptr (all ones); radius: out, B entries.
// The edge options (value range, operator, threshold, num_threads, check_finite) come from
// `options`; its loss options are not used. Throws lol::Error before writing on bad input.
LOL_API void light_cone_radius(const Options& options, const RadiusOptions& radius_options,
                               const Shape& shape, const float* prev, const float* next,
                               const float* mask, int32_t* radius);

// A histogram of radii: a count per radius value, stored sparsely (a radius may be as large as
// INT32_MAX). Histograms merge by adding counts, so shards of a dataset can be counted anywhere
// and reduced in any order with the same result. A call that throws changes nothing.
class LOL_API RadiusHistogram {
 public:
  void add(int32_t radius);                          // radius >= 0
  void add(const int32_t* radii, int64_t count);     // every radius >= 0
  void add_repeated(int32_t radius, int64_t times);  // radius >= 0, times >= 0
  void merge(const RadiusHistogram& other);
  // The smallest r with at least ceil(q * total) radii <= r; q in (0, 1]; 0 when empty. q's float
  // rounding is forgiven by under half a rank (0.3f of 10 is the 3rd; q = 1 is the largest).
  int32_t quantile(double q) const;
  int64_t total() const { return total_; }
  int64_t count(int32_t radius) const;
  const std::map<int32_t, int64_t>& bins() const { return bins_; }  // the non-empty bins

 private:
  std::map<int32_t, int64_t> bins_;
  int64_t total_ = 0;
};

}  // namespace lol
