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
  auto smaller = [](int64_t a, int64_t b) { return a < b ? a : b; };
  auto larger = [](int64_t a, int64_t b) { return a > b ? a : b; };
  // Van Herk (dilate_plane, with or without indices: sized for with): one block of backward
  // maxima and their indices (2r + 1 rows each, fewer than n where the blocks run: wider windows
  // are van_herk_group_wide's, which needs none) for a group of columns, and for the row pass
  // three transposed strips (input, maxima, indices). Sized for every radius up to `radius`, not
  // for `radius` alone: the loss sizes one workspace for its batch's largest radius, and a smaller
  // one may run the blocks where the largest does not (a heap overflow once, on the SSE2 target).
  const int64_t direct_max =
      smaller(direct_max_radius(height, width, false), direct_max_radius(height, width, true));
  auto blocks = [&](int64_t r, int64_t n) {
    return 2 * smaller(2 * r + 1, n) * kVanHerkGroupFloats;
  };
  int64_t van_herk = 0;
  if (vertical > direct_max) van_herk = blocks(vertical, height);
  if (horizontal > direct_max) {
    van_herk = larger(van_herk, blocks(horizontal, width) + 3 * kVanHerkRowStrip * width);
  }
  // The row maxima (rows padded by kVanHerkRowPad), the direct scans' row buffers, van Herk's.
  return height * (width + kVanHerkRowPad) + 6 * width + 2 * kDirectMaxRadius + van_herk;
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
  if (kernels::dilate_backward_scratch(h, w, radius) > scratch_size) {
    scratch_size = kernels::dilate_backward_scratch(h, w, radius);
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
    k.dilate_backward(argcol, argrow, seed, h, w, radius, result, false, scratch, nullptr);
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
