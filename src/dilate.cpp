// The grey-scale dilation and its vector-Jacobian product (lol/dilate.hpp). The kernels are in
// src/kernels/dilate_kernels.inl.
#include "lol/dilate.hpp"

#include "api.hpp"
#include "check.hpp"
#include "dispatch.hpp"
#include "parallel.hpp"
#include "planes.hpp"
#include "workspace.hpp"

namespace lol {
namespace kernels {

int64_t dilate_scratch(int64_t height, int64_t width, int64_t radius) {
  const int64_t vertical = radius < height - 1 ? radius : height - 1;
  const int64_t horizontal = radius < width - 1 ? radius : width - 1;
  const int64_t n = height * width;
  auto smaller = [](int64_t a, int64_t b) { return a < b ? a : b; };
  auto larger = [](int64_t a, int64_t b) { return a > b ? a : b; };
  // With indices, van Herk keeps two blocks of 2r + 1 rows in each of its four ring buffers (the
  // row pass runs on transposed strips: `width` rows of kVanHerkRowStrip floats), and the row pass
  // three transposed strips (input, maxima, indices).
  auto ring = [&](int64_t rows, int64_t r, int64_t strip) {
    return 2 * smaller(2 * r + 1, rows) * strip;
  };
  int64_t with_index = 0;
  if (vertical > kDirectMaxRadius) with_index = 4 * ring(height, vertical, width);
  if (horizontal > kDirectMaxRadius) {
    with_index = larger(
        with_index, 4 * ring(width, horizontal, kVanHerkRowStrip) + 3 * kVanHerkRowStrip * width);
  }
  // Without, two blocks of backward maxima (at most `rows` rows each) for a group of columns, and
  // for the row pass two transposed strips.
  int64_t values = 0;
  if (vertical > direct_max_radius_values(width)) {
    values = 2 * smaller(2 * vertical + 1, height) * kVanHerkGroupFloats;
  }
  if (horizontal > direct_max_radius_values(width)) {
    values = larger(values, 2 * smaller(2 * horizontal + 1, width) * kVanHerkGroupFloats +
                                2 * kVanHerkValuesStrip * width);
  }
  // Row maxima (padded, kVanHerkRowPad), the row buffers, and van Herk's.
  return n + height * kVanHerkRowPad + 6 * width + 2 * kDirectMaxRadius +
         larger(with_index, values);
}

}  // namespace kernels

namespace detail {

namespace {
void check_dilate_args(const char* api, const Shape& shape, int32_t radius, int32_t num_threads) {
  check_shape(api, shape);
  check_radius(api, radius, "radius");
  if (num_threads < 0) {
    fail(Status::invalid_argument, api,
         "num_threads = " + std::to_string(num_threads) + ", must be >= 0 (0 = all cores)");
  }
}
}  // namespace

void dilate(const char* api, const Shape& shape, const float* a, int32_t radius, float* out,
            int32_t num_threads) {
  check_dilate_args(api, shape, radius, num_threads);
  const int64_t count = shape.batch * shape.channels * shape.height * shape.width;
  check_not_null(api, a, "a");
  check_not_null(api, out, "out");
  const int64_t bytes = count * static_cast<int64_t>(sizeof(float));
  check_no_overlap(api, {{out, bytes, "out"}}, {{a, bytes, "a"}});

  const Planes planes(shape);
  const int64_t h = shape.height, w = shape.width, n = h * w;
  const int64_t items = shape.batch * shape.channels;
  const bool copies = !planes.contiguous();
  const int workers = worker_count(num_threads, items);
  const Workspace ws(api, workers, {copies ? 2 * n : 0, kernels::dilate_scratch(h, w, radius)});
  const auto& k = kernels();
  parallel_for(items, workers, [&](int64_t item, int worker) {
    float* copy = ws.get(worker);
    float* scratch = copy + (copies ? 2 * n : 0);
    const float* plane = planes.read(a, item, copy);
    float* result = planes.target(out, item, copy + n);
    k.dilate(plane, h, w, radius, result, nullptr, nullptr, scratch);
    planes.write(result, out, item);
  });
}

void dilate_backward(const char* api, const Shape& shape, const float* a, int32_t radius,
                     const float* grad_out, float* grad_a, int32_t num_threads) {
  check_dilate_args(api, shape, radius, num_threads);
  const int64_t count = shape.batch * shape.channels * shape.height * shape.width;
  check_not_null(api, a, "a");
  check_not_null(api, grad_out, "grad_out");
  check_not_null(api, grad_a, "grad_a");
  const int64_t bytes = count * static_cast<int64_t>(sizeof(float));
  check_no_overlap(api, {{grad_a, bytes, "grad_a"}},
                   {{a, bytes, "a"}, {grad_out, bytes, "grad_out"}});

  const Planes planes(shape);
  const int64_t h = shape.height, w = shape.width, n = h * w;
  const int64_t items = shape.batch * shape.channels;
  const bool copies = !planes.contiguous();
  const int workers = worker_count(num_threads, items);
  // dilated values, argcol, argrow; in NHWC three copied planes.
  int64_t scratch_size = kernels::dilate_scratch(h, w, radius);
  if (kernels::dilate_backward_scratch(h, w) > scratch_size) {
    scratch_size = kernels::dilate_backward_scratch(h, w);
  }
  const Workspace ws(api, workers, {3 * n, copies ? 3 * n : 0, scratch_size});
  const auto& k = kernels();
  parallel_for(items, workers, [&](int64_t item, int worker) {
    float* values = ws.get(worker);
    float* argcol = values + n;
    float* argrow = argcol + n;
    float* copy = argrow + n;
    float* scratch = copy + (copies ? 3 * n : 0);
    const float* plane = planes.read(a, item, copy);
    const float* seed = planes.read(grad_out, item, copy + n);
    k.dilate(plane, h, w, radius, values, argcol, argrow, scratch);
    float* result = planes.target(grad_a, item, copy + 2 * n);
    k.dilate_backward(argcol, argrow, seed, h, w, radius, result, false, scratch);
    planes.write(result, grad_a, item);
  });
}

}  // namespace detail

void dilate(const Shape& shape, const float* a, int32_t radius, float* out, int32_t num_threads) {
  detail::dilate("lol::dilate", shape, a, radius, out, num_threads);
}

void dilate_backward(const Shape& shape, const float* a, int32_t radius, const float* grad_out,
                     float* grad_a, int32_t num_threads) {
  detail::dilate_backward("lol::dilate_backward", shape, a, radius, grad_out, grad_a, num_threads);
}

}  // namespace lol
