// The C ABI (lol/lol.h): a thin checked layer over the C++ implementation. It converts the C
// structs (checking struct_size and every enum value), calls the implementation with the C
// function's name for the messages, and turns every exception into a status and
// lol_last_error's message.
#include "lol/lol.h"

#include <cstring>
#include <initializer_list>
#include <new>
#include <string>

#include "../../src/api.hpp"
#include "../../src/check.hpp"
#include "lol/error.hpp"
#include "lol/light_cone.hpp"
#include "lol/simd.hpp"
#include "lol/static_mask.hpp"
#include "lol/version.hpp"

namespace {

// This thread's last message. A fixed buffer, so that reporting a failure (out of memory above
// all) never needs memory; a longer message is cut and ends in "...".
constexpr size_t kMessageCapacity = 1024;
thread_local char last_error[kMessageCapacity];

// last_error = the parts, joined, without allocating.
int set_error(lol::Status status, std::initializer_list<const char*> parts) noexcept {
  size_t at = 0;
  for (const char* part : parts) {
    for (; *part != '\0' && at + 1 < kMessageCapacity; ++part)
      last_error[at++] = *part;
  }
  last_error[at] = '\0';
  if (at + 1 == kMessageCapacity) std::memcpy(last_error + at - 3, "...", 3);
  return static_cast<int>(status);
}

// Runs body(), mapping each failure to its status. A success leaves the message alone: it is the
// last failure's (DESIGN.md). Nothing here allocates, so an out-of-memory failure is reported as
// one (never std::terminate).
template <class Body>
int guarded(const char* api, Body&& body) noexcept {
  try {
    body();
    return LOL_OK;
  } catch (const lol::Error& e) {
    // Errors raised inside the C++ API name their C++ entry point ("lol::MaskEstimator::add: ");
    // a C caller is told the C function instead.
    const char* message = e.what();
    const char* rest = std::strstr(message, ": ");
    if (std::strncmp(message, "lol::", 5) == 0 && rest != nullptr) {
      return set_error(e.status(), {api, rest});
    }
    return set_error(e.status(), {message});
  } catch (const std::bad_alloc&) {
    return set_error(lol::Status::out_of_memory, {api, ": out of memory"});
  } catch (const std::exception& e) {
    return set_error(lol::Status::internal, {api, ": internal error: ", e.what()});
  } catch (...) {
    return set_error(lol::Status::internal, {api, ": internal error"});
  }
}

[[noreturn]] void invalid(const char* api, const std::string& message) {
  throw lol::Error(lol::Status::invalid_argument, std::string(api) + ": " + message);
}

lol::Shape to_shape(const char* api, const lol_shape* shape) {
  if (shape == nullptr) invalid(api, "shape is null");
  if (shape->layout != LOL_LAYOUT_NCHW && shape->layout != LOL_LAYOUT_NHWC) {
    invalid(api, "shape->layout = " + std::to_string(shape->layout) +
                     ", must be LOL_LAYOUT_NCHW (0) or LOL_LAYOUT_NHWC (1)");
  }
  lol::Shape s;
  s.batch = shape->batch;
  s.channels = shape->channels;
  s.height = shape->height;
  s.width = shape->width;
  s.layout = static_cast<lol::Layout>(shape->layout);
  return s;
}

// A versioned options struct must be exactly the size this library was built with.
void check_struct_size(const char* api, const char* argument, uint32_t got, size_t expected,
                       const char* type) {
  if (got != expected) {
    invalid(api, std::string(argument) + "->struct_size = " + std::to_string(got) +
                     ", must be sizeof(" + type + ") = " + std::to_string(expected) + " (call " +
                     type + "_default first)");
  }
}

// The enums are checked here, where they are still plain integers; ranges in the C++ layer.
lol::Options to_options(const char* api, const lol_options* options) {
  lol::Options o;
  if (options == nullptr) return o;
  check_struct_size(api, "options", options->struct_size, sizeof(lol_options), "lol_options");
  if (options->gradient_operator != LOL_GRADIENT_SOBEL &&
      options->gradient_operator != LOL_GRADIENT_CENTRAL) {
    invalid(api, "options->gradient_operator = " + std::to_string(options->gradient_operator) +
                     ", must be LOL_GRADIENT_SOBEL (0) or LOL_GRADIENT_CENTRAL (1)");
  }
  if (options->reduction != LOL_REDUCTION_MEAN && options->reduction != LOL_REDUCTION_SUM) {
    invalid(api, "options->reduction = " + std::to_string(options->reduction) +
                     ", must be LOL_REDUCTION_MEAN (0) or LOL_REDUCTION_SUM (1)");
  }
  if (options->check_finite != 0 && options->check_finite != 1) {
    invalid(api, "options->check_finite = " + std::to_string(options->check_finite) +
                     ", must be 0 or 1");
  }
  o.value_lo = options->value_lo;
  o.value_hi = options->value_hi;
  o.gradient_operator = static_cast<lol::GradientOperator>(options->gradient_operator);
  o.edge_threshold = options->edge_threshold;
  o.cone_sharpness = options->cone_sharpness;
  o.sigma_gate = options->sigma_gate;
  o.lambda = options->lambda;
  o.reduction = static_cast<lol::Reduction>(options->reduction);
  o.num_threads = options->num_threads;
  o.check_finite = options->check_finite != 0;
  return o;
}

lol::RadiusOptions to_radius_options(const char* api, const lol_radius_options* options) {
  lol::RadiusOptions o;
  if (options == nullptr) return o;
  check_struct_size(api, "radius_options", options->struct_size, sizeof(lol_radius_options),
                    "lol_radius_options");
  if (options->symmetric != 0 && options->symmetric != 1) {
    invalid(api, "radius_options->symmetric = " + std::to_string(options->symmetric) +
                     ", must be 0 or 1");
  }
  o.quantile = options->quantile;
  o.mask_threshold = options->mask_threshold;
  o.symmetric = options->symmetric != 0;
  o.max_radius = options->max_radius;
  return o;
}

lol::MaskOptions to_mask_options(const char* api, const lol_mask_options* options) {
  lol::MaskOptions o;
  if (options == nullptr) return o;
  check_struct_size(api, "mask_options", options->struct_size, sizeof(lol_mask_options),
                    "lol_mask_options");
  o.reference_radius = options->reference_radius;
  o.reference_quantile = options->reference_quantile;
  o.rate_lo = options->rate_lo;
  o.rate_hi = options->rate_hi;
  o.min_value = options->min_value;
  o.min_count = options->min_count;
  return o;
}

void require_handle(const char* api, const void* handle, const char* name) {
  if (handle == nullptr) invalid(api, std::string(name) + " is null");
}

}  // namespace

struct lol_radius_histogram {
  lol::RadiusHistogram impl;
};

struct lol_mask_estimator {
  lol::MaskEstimator impl;
};

extern "C" {

const char* lol_status_string(int status) {
  if (status < LOL_OK || status > LOL_ERR_INTERNAL) return "unknown status";
  return lol::status_string(static_cast<lol::Status>(status));
}

const char* lol_last_error(void) {
  return last_error;
}

const char* lol_version_string(void) {
  return lol::version_string();
}

const char* lol_simd_target(void) {
  return lol::simd_target();
}

void lol_options_default(lol_options* options) {
  if (options == nullptr) return;
  const lol::Options d;
  std::memset(options, 0, sizeof *options);
  options->struct_size = sizeof(lol_options);
  options->value_lo = d.value_lo;
  options->value_hi = d.value_hi;
  options->gradient_operator = static_cast<int32_t>(d.gradient_operator);
  options->edge_threshold = d.edge_threshold;
  options->cone_sharpness = d.cone_sharpness;
  options->sigma_gate = d.sigma_gate;
  options->lambda = d.lambda;
  options->reduction = static_cast<int32_t>(d.reduction);
  options->num_threads = d.num_threads;
  options->check_finite = d.check_finite ? 1 : 0;
}

int lol_edges(const lol_options* options, const lol_shape* shape, const float* x, float* edges) {
  constexpr const char* api = "lol_edges";
  return guarded(api, [&] {
    const lol::Options o = to_options(api, options);
    const lol::Shape s = to_shape(api, shape);
    lol::detail::edges(api, o, s, x, edges);
  });
}

int lol_edges_backward(const lol_options* options, const lol_shape* shape, const float* x,
                       const float* grad_edges, float* grad_x) {
  constexpr const char* api = "lol_edges_backward";
  return guarded(api, [&] {
    const lol::Options o = to_options(api, options);
    const lol::Shape s = to_shape(api, shape);
    lol::detail::edges_backward(api, o, s, x, grad_edges, grad_x);
  });
}

int lol_dilate(const lol_shape* shape, const float* a, int32_t radius, float* out) {
  constexpr const char* api = "lol_dilate";
  return guarded(api, [&] { lol::detail::dilate(api, to_shape(api, shape), a, radius, out, 0); });
}

int lol_dilate_backward(const lol_shape* shape, const float* a, int32_t radius,
                        const float* grad_out, float* grad_a) {
  constexpr const char* api = "lol_dilate_backward";
  return guarded(api, [&] {
    lol::detail::dilate_backward(api, to_shape(api, shape), a, radius, grad_out, grad_a, 0);
  });
}

int lol_loss(const lol_options* options, const lol_shape* shape, const float* pred,
             const float* prev, const float* mask, const int32_t* radius, const float* sigma,
             float* loss, float* emerge, float* vanish, float* grad_pred) {
  constexpr const char* api = "lol_loss";
  return guarded(api, [&] {
    if (loss == nullptr) invalid(api, "loss is null");
    const lol::Options o = to_options(api, options);
    const lol::Shape s = to_shape(api, shape);
    lol::LossInputs in;
    in.pred = pred;
    in.prev = prev;
    in.mask = mask;
    in.radius = radius;
    in.sigma = sigma;
    lol::LossOutputs out;
    out.emerge = emerge;
    out.vanish = vanish;
    out.grad_pred = grad_pred;
    // `loss` is checked against the other buffers too, so it is written only after success.
    const float value = lol::detail::loss(api, o, s, in, out, loss);
    *loss = value;
  });
}

void lol_radius_options_default(lol_radius_options* options) {
  if (options == nullptr) return;
  const lol::RadiusOptions d;
  std::memset(options, 0, sizeof *options);
  options->struct_size = sizeof(lol_radius_options);
  options->quantile = d.quantile;
  options->mask_threshold = d.mask_threshold;
  options->symmetric = d.symmetric ? 1 : 0;
  options->max_radius = d.max_radius;
}

int lol_light_cone_radius(const lol_options* options, const lol_radius_options* radius_options,
                          const lol_shape* shape, const float* prev, const float* next,
                          const float* mask, int32_t* radius) {
  constexpr const char* api = "lol_light_cone_radius";
  return guarded(api, [&] {
    const lol::Options o = to_options(api, options);
    const lol::RadiusOptions ro = to_radius_options(api, radius_options);
    const lol::Shape s = to_shape(api, shape);
    lol::detail::light_cone_radius(api, o, ro, s, prev, next, mask, radius);
  });
}

int lol_radius_histogram_create(lol_radius_histogram** out) {
  constexpr const char* api = "lol_radius_histogram_create";
  return guarded(api, [&] {
    require_handle(api, out, "out");
    *out = new lol_radius_histogram{};
  });
}

void lol_radius_histogram_destroy(lol_radius_histogram* histogram) {
  delete histogram;
}

int lol_radius_histogram_add(lol_radius_histogram* histogram, const int32_t* radii, int64_t count) {
  constexpr const char* api = "lol_radius_histogram_add";
  return guarded(api, [&] {
    require_handle(api, histogram, "histogram");
    if (count < 0) invalid(api, "count = " + std::to_string(count) + ", must be >= 0");
    if (count > 0) require_handle(api, radii, "radii");
    histogram->impl.add(radii, count);  // all or nothing; checks count before any allocation
  });
}

int lol_radius_histogram_merge(lol_radius_histogram* into, const lol_radius_histogram* from) {
  constexpr const char* api = "lol_radius_histogram_merge";
  return guarded(api, [&] {
    require_handle(api, into, "into");
    require_handle(api, from, "from");
    if (into == from) invalid(api, "into and from are the same histogram");
    into->impl.merge(from->impl);
  });
}

int lol_radius_histogram_quantile(const lol_radius_histogram* histogram, float q, int32_t* radius) {
  constexpr const char* api = "lol_radius_histogram_quantile";
  return guarded(api, [&] {
    require_handle(api, histogram, "histogram");
    require_handle(api, radius, "radius");
    if (!(q > 0.0f && q <= 1.0f)) {
      invalid(api, "q = " + lol::detail::show(q) + ", must be in (0, 1]");
    }
    *radius = histogram->impl.quantile(q);
  });
}

int lol_radius_histogram_total(const lol_radius_histogram* histogram, int64_t* total) {
  constexpr const char* api = "lol_radius_histogram_total";
  return guarded(api, [&] {
    require_handle(api, histogram, "histogram");
    require_handle(api, total, "total");
    *total = histogram->impl.total();
  });
}

void lol_mask_options_default(lol_mask_options* options) {
  if (options == nullptr) return;
  const lol::MaskOptions d;
  std::memset(options, 0, sizeof *options);
  options->struct_size = sizeof(lol_mask_options);
  options->reference_radius = d.reference_radius;
  options->reference_quantile = d.reference_quantile;
  options->rate_lo = d.rate_lo;
  options->rate_hi = d.rate_hi;
  options->min_value = d.min_value;
  options->min_count = d.min_count;
}

int lol_mask_estimator_create(const lol_mask_options* options, int64_t height, int64_t width,
                              lol_mask_estimator** out) {
  constexpr const char* api = "lol_mask_estimator_create";
  return guarded(api, [&] {
    require_handle(api, out, "out");
    lol::MaskEstimator estimator(to_mask_options(api, options), height, width);
    *out = new lol_mask_estimator{std::move(estimator)};
  });
}

void lol_mask_estimator_destroy(lol_mask_estimator* estimator) {
  delete estimator;
}

int lol_mask_estimator_add(lol_mask_estimator* estimator, const lol_options* options,
                           const lol_shape* shape, const float* prev, const float* next) {
  constexpr const char* api = "lol_mask_estimator_add";
  return guarded(api, [&] {
    require_handle(api, estimator, "estimator");
    const lol::Options o = to_options(api, options);
    const lol::Shape s = to_shape(api, shape);
    estimator->impl.add(o, s, prev, next);
  });
}

int lol_mask_estimator_merge(lol_mask_estimator* into, const lol_mask_estimator* from) {
  constexpr const char* api = "lol_mask_estimator_merge";
  return guarded(api, [&] {
    require_handle(api, into, "into");
    require_handle(api, from, "from");
    into->impl.merge(from->impl);
  });
}

int lol_mask_estimator_save(const lol_mask_estimator* estimator, void* buffer, size_t capacity,
                            size_t* size) {
  constexpr const char* api = "lol_mask_estimator_save";
  return guarded(api, [&] {
    require_handle(api, estimator, "estimator");
    require_handle(api, size, "size");
    const std::vector<uint8_t> bytes = estimator->impl.save();
    if (buffer != nullptr && capacity < bytes.size()) {
      invalid(api, "capacity = " + std::to_string(capacity) + ", the estimator needs " +
                       std::to_string(bytes.size()) + " bytes");
    }
    if (buffer != nullptr) std::memcpy(buffer, bytes.data(), bytes.size());
    *size = bytes.size();
  });
}

int lol_mask_estimator_load(const void* buffer, size_t size, lol_mask_estimator** out) {
  constexpr const char* api = "lol_mask_estimator_load";
  return guarded(api, [&] {
    require_handle(api, out, "out");
    require_handle(api, buffer, "buffer");
    lol::MaskEstimator estimator = lol::MaskEstimator::load(buffer, size);
    *out = new lol_mask_estimator{std::move(estimator)};
  });
}

int lol_mask_estimator_finalize(const lol_mask_estimator* estimator, float* mask,
                                int32_t* reference_radius) {
  constexpr const char* api = "lol_mask_estimator_finalize";
  return guarded(api, [&] {
    require_handle(api, estimator, "estimator");
    require_handle(api, mask, "mask");
    int32_t r = 0;
    const std::vector<float> m = estimator->impl.finalize(&r);
    std::memcpy(mask, m.data(), m.size() * sizeof(float));
    if (reference_radius) *reference_radius = r;
  });
}

}  // extern "C"
