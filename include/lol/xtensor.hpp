// xtensor adaptors over lol's C++ API: pass xt::xtensor / xt::xarray / xt::adapt(...) containers
// and get xtensor results. Header-only; link lol::xtensor (lol::lol plus xtensor).
//
// Every tensor argument must be 4-d (B, C, H, W) in its dimension order for Layout::nchw, or
// (B, H, W, C) for Layout::nhwc, row-major and contiguous; the mask is 2-d (H, W). Anything else
// throws lol::Error(Status::shape) naming the argument.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <xtensor/xadapt.hpp>
#include <xtensor/xtensor.hpp>

#include "lol/dilate.hpp"
#include "lol/edges.hpp"
#include "lol/error.hpp"
#include "lol/loss.hpp"

namespace lol::xt_adaptors {

// The data pointer of a contiguous row-major container, after checking it has `dims` dimensions.
template <class E>
const float* contiguous_data(const E& e, std::size_t dims, const char* api, const char* name) {
  if (e.dimension() != dims) {
    throw Error(Status::shape, std::string(api) + ": " + name + " has " +
                                   std::to_string(e.dimension()) + " dimensions, must have " +
                                   std::to_string(dims));
  }
  // xtensor gives size-1 dimensions a stride of 0: only the others must match row-major order.
  std::ptrdiff_t expected = 1;
  for (std::size_t k = dims; k-- > 0;) {
    const auto extent = static_cast<std::ptrdiff_t>(e.shape()[k]);
    if (extent > 1 && static_cast<std::ptrdiff_t>(e.strides()[k]) != expected) {
      throw Error(Status::shape,
                  std::string(api) + ": " + name + " must be row-major and contiguous (dimension " +
                      std::to_string(k) + " has stride " + std::to_string(e.strides()[k]) +
                      ", expected " + std::to_string(expected) + ")");
    }
    expected *= extent;
  }
  return e.data() + e.data_offset();
}

template <class E>
Shape shape_of(const E& e, Layout layout, const char* api, const char* name) {
  contiguous_data(e, 4, api, name);
  const auto& s = e.shape();
  if (layout == Layout::nhwc) {
    return {static_cast<int64_t>(s[0]), static_cast<int64_t>(s[3]), static_cast<int64_t>(s[1]),
            static_cast<int64_t>(s[2]), layout};
  }
  return {static_cast<int64_t>(s[0]), static_cast<int64_t>(s[1]), static_cast<int64_t>(s[2]),
          static_cast<int64_t>(s[3]), layout};
}

template <class E>
xt::xtensor<float, 4> empty_like(const E& e) {
  const auto& s = e.shape();
  return xt::xtensor<float, 4>::from_shape({s[0], s[1], s[2], s[3]});
}

}  // namespace lol::xt_adaptors

namespace lol {

// E(x), shaped like x.
template <class E>
xt::xtensor<float, 4> edges(const Options& options, const E& x, Layout layout = Layout::nchw) {
  const Shape shape = xt_adaptors::shape_of(x, layout, "lol::edges", "x");
  auto out = xt_adaptors::empty_like(x);
  edges(options, shape, x.data() + x.data_offset(), out.data());
  return out;
}

// Dilate_r(a), shaped like a.
template <class E>
xt::xtensor<float, 4> dilate(const E& a, int32_t radius, Layout layout = Layout::nchw,
                             int32_t num_threads = 0) {
  const Shape shape = xt_adaptors::shape_of(a, layout, "lol::dilate", "a");
  auto out = xt_adaptors::empty_like(a);
  dilate(shape, a.data() + a.data_offset(), radius, out.data(), num_threads);
  return out;
}

struct LossResult {
  float loss = 0.0f;
  xt::xtensor<float, 1> emerge, vanish;  // B entries, unweighted
  xt::xtensor<float, 4> grad_pred;       // like pred; empty when not asked for
};

// The loss of pred given prev. mask: nullptr or an (H, W) container; sigma: empty for w_b = 1.
template <class P, class Q, class M = xt::xtensor<float, 2>>
LossResult loss(const Options& options, const P& pred, const Q& prev,
                const std::vector<int32_t>& radius, Layout layout = Layout::nchw,
                const M* mask = nullptr, const std::vector<float>& sigma = {},
                bool with_gradient = true) {
  constexpr const char* api = "lol::loss";
  const Shape shape = xt_adaptors::shape_of(pred, layout, api, "pred");
  xt_adaptors::shape_of(prev, layout, api, "prev");
  if (!std::equal(prev.shape().begin(), prev.shape().end(), pred.shape().begin())) {
    throw Error(Status::shape, std::string(api) + ": prev and pred must have the same shape");
  }
  const auto batch = static_cast<std::size_t>(shape.batch);
  if (radius.size() != batch) {
    throw Error(Status::shape, std::string(api) + ": radius has " + std::to_string(radius.size()) +
                                   " entries, must have batch = " + std::to_string(batch));
  }
  if (!sigma.empty() && sigma.size() != batch) {
    throw Error(Status::shape, std::string(api) + ": sigma has " + std::to_string(sigma.size()) +
                                   " entries, must have 0 or batch = " + std::to_string(batch));
  }
  LossInputs in;
  in.pred = pred.data() + pred.data_offset();
  in.prev = prev.data() + prev.data_offset();
  in.radius = radius.data();
  in.sigma = sigma.empty() ? nullptr : sigma.data();
  if (mask != nullptr) {
    in.mask = xt_adaptors::contiguous_data(*mask, 2, api, "mask");
    if (static_cast<int64_t>(mask->shape()[0]) != shape.height ||
        static_cast<int64_t>(mask->shape()[1]) != shape.width) {
      throw Error(Status::shape, std::string(api) + ": mask must be (H, W) = (" +
                                     std::to_string(shape.height) + ", " +
                                     std::to_string(shape.width) + ")");
    }
  }
  LossResult result;
  result.emerge = xt::xtensor<float, 1>::from_shape({batch});
  result.vanish = xt::xtensor<float, 1>::from_shape({batch});
  LossOutputs out;
  out.emerge = result.emerge.data();
  out.vanish = result.vanish.data();
  if (with_gradient) {
    result.grad_pred = xt_adaptors::empty_like(pred);
    out.grad_pred = result.grad_pred.data();
  }
  result.loss = loss(options, shape, in, out);
  return result;
}

}  // namespace lol
