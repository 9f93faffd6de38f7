// The C ABI (lol/lol.h): a thin checked layer over the C++ implementation. It converts the C
// structs (checking struct_size and every enum value), calls the implementation with the C
// function's name for the messages, and turns every exception into a status and
// lol_last_error's message.
#include "lol/lol.h"

#include <cstring>
#include <new>
#include <string>

#include "../../src/api.hpp"
#include "lol/error.hpp"
#include "lol/simd.hpp"
#include "lol/version.hpp"

namespace {

thread_local std::string last_error;

int set_error(lol::Status status, const char* message) noexcept {
  try {
    last_error = message;
  } catch (...) {
    last_error.clear();  // no memory for the message: the status still says what happened
  }
  return static_cast<int>(status);
}

// Runs body(), mapping each failure to its status. Clears the message on success.
template <class Body>
int guarded(const char* api, Body&& body) noexcept {
  try {
    body();
    last_error.clear();
    return LOL_OK;
  } catch (const lol::Error& e) {
    return set_error(e.status(), e.what());
  } catch (const std::bad_alloc&) {
    return set_error(lol::Status::out_of_memory, (std::string(api) + ": out of memory").c_str());
  } catch (const std::exception& e) {
    return set_error(lol::Status::internal,
                     (std::string(api) + ": internal error: " + e.what()).c_str());
  } catch (...) {
    return set_error(lol::Status::internal, (std::string(api) + ": internal error").c_str());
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

// The enums are checked here, where they are still plain integers; ranges in the C++ layer.
lol::Options to_options(const char* api, const lol_options* options) {
  lol::Options o;
  if (options == nullptr) return o;
  if (options->struct_size != sizeof(lol_options)) {
    invalid(api, "options->struct_size = " + std::to_string(options->struct_size) +
                     ", must be sizeof(lol_options) = " + std::to_string(sizeof(lol_options)) +
                     " (call lol_options_default first)");
  }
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

}  // namespace

extern "C" {

const char* lol_status_string(int status) {
  if (status < LOL_OK || status > LOL_ERR_INTERNAL) return "unknown status";
  return lol::status_string(static_cast<lol::Status>(status));
}

const char* lol_last_error(void) {
  return last_error.c_str();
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
    lol::detail::edges(api, to_options(api, options), to_shape(api, shape), x, edges);
  });
}

int lol_edges_backward(const lol_options* options, const lol_shape* shape, const float* x,
                       const float* grad_edges, float* grad_x) {
  constexpr const char* api = "lol_edges_backward";
  return guarded(api, [&] {
    lol::detail::edges_backward(api, to_options(api, options), to_shape(api, shape), x, grad_edges,
                                grad_x);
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

}  // extern "C"
