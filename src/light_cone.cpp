// The light-cone radius r_t and the radius histogram (lol/light_cone.hpp). One chessboard
// distance transform per plane and direction (src/transition.cpp), then a counting quantile.
#include "lol/light_cone.hpp"

#include <cmath>
#include <string>

#include "api.hpp"
#include "check.hpp"
#include "dispatch.hpp"
#include "parallel.hpp"
#include "planes.hpp"
#include "transition.hpp"
#include "workspace.hpp"

namespace lol {
namespace detail {

void check_radius_options(const char* api, const RadiusOptions& o) {
  if (!(o.quantile > 0.0f && o.quantile <= 1.0f)) {
    fail(Status::invalid_argument, api,
         "radius_options.quantile = " + show(o.quantile) + ", must be in (0, 1]");
  }
  if (!(o.mask_threshold >= 0.0f && o.mask_threshold <= 1.0f)) {
    fail(Status::invalid_argument, api,
         "radius_options.mask_threshold = " + show(o.mask_threshold) + ", must be in [0, 1]");
  }
  if (o.max_radius < -1) {
    fail(Status::invalid_argument, api,
         "radius_options.max_radius = " + std::to_string(o.max_radius) +
             ", must be >= 0, or -1 for max(H, W)");
  }
}

void check_mask_values(const char* api, const float* mask, int64_t n, bool finite) {
  if (mask == nullptr) return;
  if (finite) check_finite(api, mask, n, "mask");
  for (int64_t p = 0; p < n; ++p) {
    if (!(mask[p] >= 0.0f && mask[p] <= 1.0f)) {
      fail(Status::invalid_argument, api,
           "mask[" + std::to_string(p) + "] = " + show(mask[p]) + ", must be in [0, 1]");
    }
  }
}

int32_t radius_cap(const RadiusOptions& o, int64_t h, int64_t w) {
  return o.max_radius >= 0 ? o.max_radius : static_cast<int32_t>(h > w ? h : w);
}

void light_cone_radius(const char* api, const Options& options, const RadiusOptions& ro,
                       const Shape& shape, const float* prev, const float* next, const float* mask,
                       int32_t* radius) {
  check_options(api, options);
  check_radius_options(api, ro);
  const int64_t count = check_shape(api, shape);
  check_not_null(api, prev, "prev");
  check_not_null(api, next, "next");
  check_not_null(api, radius, "radius");
  const int64_t n = shape.height * shape.width, f = sizeof(float);
  check_no_overlap(api, {{radius, shape.batch * static_cast<int64_t>(sizeof(int32_t)), "radius"}},
                   {{prev, count * f, "prev"}, {next, count * f, "next"}, {mask, n * f, "mask"}});
  if (options.check_finite) {
    const int workers = worker_count(options.num_threads, shape.batch * shape.channels);
    check_frame(api, prev, count, "prev", workers);
    check_frame(api, next, count, "next", workers);
  }
  check_mask_values(api, mask, n, options.check_finite);

  const Planes planes(shape);
  const int64_t items = shape.batch * shape.channels;
  const int32_t cap = radius_cap(ro, shape.height, shape.width);
  // Real distances are < max(H, W); a larger cap only matters for an empty source, whose
  // distances are all `none`. So the counts never need more than max(H, W) + 1 bins.
  const int32_t side = radius_cap({}, shape.height, shape.width);  // max(H, W)
  const int32_t none = cap < side ? cap : side;
  const int workers = worker_count(options.num_threads, items);
  const int64_t count_slots = 2 * (static_cast<int64_t>(none) + 2);  // none + 1 int64 counts
  const Workspace ws(api, workers,
                     {count_slots, TransitionPlane::slots(shape.height, shape.width)});
  const Workspace per_call(api, 1, {items});
  int32_t* per_plane = per_call.get_int(0);
  const auto params = edge_params(options);
  const auto& k = kernels();
  parallel_for(items, workers, [&](int64_t item, int worker) {
    auto* counts = reinterpret_cast<int64_t*>(ws.get(worker));
    TransitionPlane t(ws.get(worker) + count_slots, shape.height, shape.width);
    t.compute(k, params, planes, prev, next, item, none, true, ro.symmetric);
    int32_t r = quantile_distance(k, t.e_next, t.to_prev, mask, ro.mask_threshold, n, none,
                                  ro.quantile, counts);
    if (ro.symmetric) {
      const int32_t back = quantile_distance(k, t.e_prev, t.to_next, mask, ro.mask_threshold, n,
                                             none, ro.quantile, counts);
      r = back > r ? back : r;
    }
    per_plane[item] = r == none ? cap : r;
  });
  for (int64_t b = 0; b < shape.batch; ++b) {
    int32_t r = 0;
    for (int64_t c = 0; c < shape.channels; ++c) {
      const int32_t rc = per_plane[b * shape.channels + c];
      r = rc > r ? rc : r;
    }
    radius[b] = r;
  }
}

}  // namespace detail

void light_cone_radius(const Options& options, const RadiusOptions& radius_options,
                       const Shape& shape, const float* prev, const float* next, const float* mask,
                       int32_t* radius) {
  detail::light_cone_radius("lol::light_cone_radius", options, radius_options, shape, prev, next,
                            mask, radius);
}

void RadiusHistogram::add(int32_t radius) {
  add_repeated(radius, 1);
}

namespace {
[[noreturn]] void too_many(const char* api) {
  throw Error(Status::invalid_argument, std::string(api) + ": the total would exceed 2^63 - 1");
}
}  // namespace

void RadiusHistogram::add_repeated(int32_t radius, int64_t times) {
  constexpr const char* api = "lol::RadiusHistogram::add";
  if (radius < 0 || times < 0) {
    throw Error(Status::invalid_argument,
                std::string(api) + ": radius = " + std::to_string(radius) +
                    ", times = " + std::to_string(times) + ": both must be >= 0");
  }
  int64_t total = 0;
  if (__builtin_add_overflow(total_, times, &total)) too_many(api);
  if (times == 0) return;
  bins_[radius] += times;  // <= total: cannot overflow
  total_ = total;
}

void RadiusHistogram::add(const int32_t* radii, int64_t count) {
  constexpr const char* api = "lol::RadiusHistogram::add";
  if (count < 0) {
    throw Error(Status::invalid_argument,
                std::string(api) + ": count = " + std::to_string(count) + ", must be >= 0");
  }
  if (count > detail::kMaxBufferBytes / static_cast<int64_t>(sizeof(int32_t))) {
    throw Error(Status::invalid_argument,
                std::string(api) + ": count = " + std::to_string(count) +
                    ": no buffer holds that many radii (at most 2^56 bytes)");
  }
  if (count > 0 && radii == nullptr) {
    throw Error(Status::invalid_argument, std::string(api) + ": radii is null");
  }
  for (int64_t k = 0; k < count; ++k) {
    if (radii[k] < 0) {
      throw Error(Status::invalid_argument, std::string(api) + ": radii[" + std::to_string(k) +
                                                "] = " + std::to_string(radii[k]) +
                                                ", must be >= 0");
    }
  }
  int64_t total = 0;
  if (__builtin_add_overflow(total_, count, &total)) too_many(api);
  RadiusHistogram staged = *this;  // all or nothing, should an insertion fail
  for (int64_t k = 0; k < count; ++k)
    ++staged.bins_[radii[k]];
  staged.total_ = total;
  *this = std::move(staged);
}

void RadiusHistogram::merge(const RadiusHistogram& other) {
  int64_t total = 0;
  if (__builtin_add_overflow(total_, other.total_, &total)) too_many("lol::RadiusHistogram::merge");
  RadiusHistogram staged = *this;
  for (const auto& [radius, n] : other.bins_)
    staged.bins_[radius] += n;
  staged.total_ = total;
  *this = std::move(staged);
}

int64_t RadiusHistogram::count(int32_t radius) const {
  const auto it = bins_.find(radius);
  return it == bins_.end() ? 0 : it->second;
}

int32_t RadiusHistogram::quantile(double q) const {
  if (!(q > 0.0 && q <= 1.0)) {
    throw Error(Status::invalid_argument,
                "lol::RadiusHistogram::quantile: q = " + detail::show(q) + ", must be in (0, 1]");
  }
  if (total_ == 0) return 0;
  const int64_t needed = detail::quantile_rank(q, total_);
  int64_t seen = 0;
  for (const auto& [radius, n] : bins_) {
    seen += n;
    if (seen >= needed) return radius;
  }
  return bins_.rbegin()->first;
}

}  // namespace lol
