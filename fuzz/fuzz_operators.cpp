// The operators: lol_edges, lol_edges_backward, lol_dilate and lol_dilate_backward with fuzzed
// shapes, options, radii and data, the output sometimes aliased onto an input. Checks: no
// sanitizer report; a failure writes nothing and names the function; a shape no buffer can have
// is refused; on success E is in [0, 1] (finite inputs), E's gradient is finite (sane options,
// a moderate grad_edges, and x in range or check_finite on), the dilation is the brute-force
// window maximum, and the other layout gives the same bits.
#include "fuzz_common.hpp"

using namespace lol_fuzz;

namespace {

// The window maximum of every plane (NCHW or NHWC), clipped at the border, by brute force.
// NaN-free input only (max of NaN is not defined here).
std::vector<float> brute_dilate(const std::vector<float>& a, const lol_shape& s, int32_t r) {
  std::vector<float> out(a.size());
  const int64_t c = s.channels, h = s.height, w = s.width;
  auto at = [&](int64_t b, int64_t ic, int64_t i, int64_t j) {
    return static_cast<size_t>(s.layout == LOL_LAYOUT_NCHW ? ((b * c + ic) * h + i) * w + j
                                                           : ((b * h + i) * w + j) * c + ic);
  };
  for (int64_t b = 0; b < s.batch; ++b) {
    for (int64_t ic = 0; ic < c; ++ic) {
      for (int64_t i = 0; i < h; ++i) {
        for (int64_t j = 0; j < w; ++j) {
          float m = -INFINITY;
          for (int64_t y = i - r < 0 ? 0 : i - r; y <= i + r && y < h; ++y) {
            for (int64_t x = j - r < 0 ? 0 : j - r; x <= j + r && x < w; ++x) {
              m = a[at(b, ic, y, x)] > m ? a[at(b, ic, y, x)] : m;
            }
          }
          out[at(b, ic, i, j)] = m;
        }
      }
    }
  }
  return out;
}

bool no_nan(const std::vector<float>& x) {
  for (float v : x) {
    if (std::isnan(v)) return false;
  }
  return true;
}

// Finite and small enough that sums of a few thousand stay finite.
bool moderate(const std::vector<float>& x) {
  for (float v : x) {
    if (!(std::fabs(v) <= 1e30f)) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Input in(data, size);
  const uint8_t op = in.byte() % 4;
  bool sane = false;
  const lol_options o = options(in, &sane);
  const Shape s = shape(in, 3, 3, 24);
  if (!s.callable()) return 0;
  const int64_t n = s.storage();
  const int32_t radius = in.integer(0, 30);
  std::vector<float> x(static_cast<size_t>(n)), g(static_cast<size_t>(n));
  bool bounded = false;
  fill(in, x, o.value_lo, o.value_hi, &bounded);
  fill(in, g, -1.0f, 1.0f, nullptr);
  std::vector<float> out = sentinels(n);
  const uint8_t alias = in.byte();
  float* out_arg = alias == 0xff ? x.data() : out.data();  // in place: must be refused
  const std::vector<float> x_before = x;

  static const char* const names[] = {"lol_edges", "lol_edges_backward", "lol_dilate",
                                      "lol_dilate_backward"};
  auto call = [&](const lol_shape& shape, const float* a, const float* grad, float* result) {
    switch (op) {
      case 0:
        return lol_edges(&o, &shape, a, result);
      case 1:
        return lol_edges_backward(&o, &shape, a, grad, result);
      case 2:
        return lol_dilate(&shape, a, radius, result);
      default:
        return lol_dilate_backward(&shape, a, radius, grad, result);
    }
  };
  const int status = call(s.shape, x.data(), g.data(), out_arg);
  check_status(status, names[op]);
  if (s.must_fail() || out_arg == x.data()) {
    require(status != LOL_OK, "accepted a call it must refuse", names[op]);
  }
  if (status != LOL_OK) {
    require(untouched(out.data(), n), "a failed call wrote its output", names[op]);
    require(same_bits(x, x_before), "a failed call wrote its input", names[op]);
    return 0;
  }

  if (op == 0 && moderate(x)) {
    for (float e : out) {
      require(e >= 0.0f && e <= 1.0f, "an edge value outside [0, 1]", std::to_string(e));
    }
  }
  if (op == 2 && no_nan(x)) {
    const std::vector<float> expected = brute_dilate(x, s.shape, radius);
    for (size_t k = 0; k < out.size(); ++k) {
      require(out[k] == expected[k], "the dilation is not the window maximum",
              std::to_string(out[k]) + " != " + std::to_string(expected[k]));
    }
  }
  // With check_finite on, any x it accepts (within +-2^124) gives a finite gradient.
  const bool frame_ok = bounded || o.check_finite;
  if ((op == 1 && sane && frame_ok && moderate(g)) || (op == 3 && moderate(g))) {
    require(all_finite(out.data(), n), "a gradient is not finite", names[op]);
  }

  lol_shape t = s.shape;
  t.layout = s.shape.layout == LOL_LAYOUT_NCHW ? LOL_LAYOUT_NHWC : LOL_LAYOUT_NCHW;
  const std::vector<float> xt = other_layout(x, s.shape), gt = other_layout(g, s.shape);
  std::vector<float> out2(static_cast<size_t>(n));
  require(call(t, xt.data(), gt.data(), out2.data()) == LOL_OK, "the other layout failed",
          names[op]);
  require(same_bits(out, other_layout(out2, t)), "the other layout gives other bits", names[op]);
  return 0;
}
