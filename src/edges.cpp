// The boundary extractor E(x) and its vector-Jacobian product (lol/edges.hpp). The kernels are in
// src/kernels/edges_kernels.inl.
#include "lol/edges.hpp"

#include <cmath>
#include <limits>

#include "api.hpp"
#include "check.hpp"
#include "dispatch.hpp"
#include "parallel.hpp"
#include "planes.hpp"
#include "workspace.hpp"

namespace lol {
namespace detail {

kernels::EdgeParams edge_params(const Options& options) noexcept {
  kernels::EdgeParams p;
  const bool central = options.gradient_operator == GradientOperator::central;
  const float range = options.value_hi - options.value_lo;
  // The response to a full-range step: 4 (hi - lo) for Sobel, (hi - lo) / 2 for central.
  const float full = central ? range * 0.5f : range * 4.0f;
  p.central = central;
  p.offset = options.edge_threshold * full;
  p.ramp_scale = 1.0f / ((1.0f - options.edge_threshold) * full);
  // The kernels multiply by ramp_scale instead of dividing by (1 - t) g_full: make sure a
  // full-range step still lands on E = 1 (at most a few ulps up).
  while ((full - p.offset) * p.ramp_scale < 1.0f)
    p.ramp_scale = std::nextafter(p.ramp_scale, std::numeric_limits<float>::infinity());
  return p;
}

void edges(const char* api, const Options& options, const Shape& shape, const float* x,
           float* out) {
  check_options(api, options);
  const int64_t count = check_shape(api, shape);
  check_not_null(api, x, "x");
  check_not_null(api, out, "edges");
  const int64_t bytes = count * static_cast<int64_t>(sizeof(float));
  check_no_overlap(api, {{out, bytes, "edges"}}, {{x, bytes, "x"}});
  if (options.check_finite) check_frame(api, x, count, "x");

  const Planes planes(shape);
  const int64_t n = planes.plane_size(), items = shape.batch * shape.channels;
  const bool copies = !planes.contiguous();
  const int workers = worker_count(options.num_threads, items);
  const Workspace ws(api, workers, {copies ? 2 * n : 0, kernels::edges_scratch(shape.width)});
  const auto params = edge_params(options);
  const auto& k = kernels();
  parallel_for(items, workers, [&](int64_t item, int worker) {
    float* in_copy = ws.get(worker);
    float* out_copy = in_copy + (copies ? n : 0);
    float* scratch = in_copy + (copies ? 2 * n : 0);
    const float* plane = planes.read(x, item, in_copy);
    float* e = planes.target(out, item, out_copy);
    k.edges(params, plane, shape.height, shape.width, e, nullptr, nullptr, scratch);
    planes.write(e, out, item);
  });
}

void edges_backward(const char* api, const Options& options, const Shape& shape, const float* x,
                    const float* grad_edges, float* grad_x) {
  check_options(api, options);
  const int64_t count = check_shape(api, shape);
  check_not_null(api, x, "x");
  check_not_null(api, grad_edges, "grad_edges");
  check_not_null(api, grad_x, "grad_x");
  const int64_t bytes = count * static_cast<int64_t>(sizeof(float));
  check_no_overlap(api, {{grad_x, bytes, "grad_x"}},
                   {{x, bytes, "x"}, {grad_edges, bytes, "grad_edges"}});
  if (options.check_finite) {
    check_frame(api, x, count, "x");
    check_finite(api, grad_edges, count, "grad_edges");
  }

  const Planes planes(shape);
  const int64_t h = shape.height, w = shape.width, n = h * w;
  const int64_t items = shape.batch * shape.channels;
  const bool copies = !planes.contiguous();
  const int workers = worker_count(options.num_threads, items);
  const int64_t scratch = kernels::edges_backward_scratch(w) > kernels::edges_scratch(w)
                              ? kernels::edges_backward_scratch(w)
                              : kernels::edges_scratch(w);
  // e, gxq, gyq, and in NHWC the three copied planes.
  const Workspace ws(api, workers, {3 * n, copies ? 3 * n : 0, scratch});
  const auto params = edge_params(options);
  const auto& k = kernels();
  parallel_for(items, workers, [&](int64_t item, int worker) {
    float* e = ws.get(worker);
    float* gxq = e + n;
    float* gyq = gxq + n;
    float* copy = gyq + n;
    float* tmp = copy + (copies ? 3 * n : 0);
    const float* plane = planes.read(x, item, copy);
    const float* g = planes.read(grad_edges, item, copy + n);
    k.edges(params, plane, h, w, e, gxq, gyq, tmp);
    float* out = planes.target(grad_x, item, copy + 2 * n);
    k.edges_backward(params, g, gxq, gyq, h, w, 1.0f, out, tmp);
    planes.write(out, grad_x, item);
  });
}

}  // namespace detail

void edges(const Options& options, const Shape& shape, const float* x, float* out) {
  detail::edges("lol::edges", options, shape, x, out);
}

void edges_backward(const Options& options, const Shape& shape, const float* x,
                    const float* grad_edges, float* grad_x) {
  detail::edges_backward("lol::edges_backward", options, shape, x, grad_edges, grad_x);
}

}  // namespace lol
