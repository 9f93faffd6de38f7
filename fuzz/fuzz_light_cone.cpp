// lol_light_cone_radius with fuzzed shapes, edge options, radius options (quantile, mask
// threshold, symmetric, cap), mask and data. Checks: no sanitizer report; a failure writes
// nothing and names the function; a shape no buffer can have is refused; on success every
// radius is in [0, cap], and the other layout and another thread count give the same radii.
#include <algorithm>

#include "fuzz_common.hpp"

using namespace lol_fuzz;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Input in(data, size);
  lol_options o = options(in, nullptr);
  lol_radius_options ro;
  lol_radius_options_default(&ro);
  const uint8_t how = in.byte();
  if (how >= 4) {
    ro.quantile = in.number(0.0f, 1.0f);
    ro.mask_threshold = in.number(0.0f, 1.0f);
    ro.symmetric = in.integer(0, 1);
    ro.max_radius = in.integer(-1, 40);
  }
  if (how == 1) ro.struct_size = in.u32();
  const Shape s = shape(in, 3, 3, 24);
  if (!s.callable()) return 0;
  const int64_t n = s.storage();
  const int64_t batch = s.must_fail() ? kSmall : s.shape.batch;
  const int64_t plane = s.must_fail() ? kSmall : s.shape.height * s.shape.width;
  std::vector<float> prev(static_cast<size_t>(n)), next(static_cast<size_t>(n)), mask;
  fill(in, prev, o.value_lo, o.value_hi, nullptr);
  fill(in, next, o.value_lo, o.value_hi, nullptr);
  const uint8_t optional = in.byte();
  if (optional & 1) {
    mask.resize(static_cast<size_t>(plane));
    for (float& v : mask)
      v = in.number(0.0f, 1.0f);
  }
  std::vector<int32_t> radius(static_cast<size_t>(batch), INT32_MIN);
  int32_t* radius_arg = radius.data();
  if ((optional & 6) == 6) radius_arg = reinterpret_cast<int32_t*>(next.data());  // aliased
  const std::vector<float> next_before = next;

  const int status =
      lol_light_cone_radius(&o, (optional & 8) ? nullptr : &ro, &s.shape, prev.data(), next.data(),
                            mask.empty() ? nullptr : mask.data(), radius_arg);
  check_status(status, "lol_light_cone_radius");
  if (s.must_fail() || radius_arg != radius.data()) {
    require(status != LOL_OK, "accepted a call it must refuse");
  }
  if (status != LOL_OK) {
    require(std::all_of(radius.begin(), radius.end(), [](int32_t r) { return r == INT32_MIN; }),
            "a failed call wrote radius");
    require(same_bits(next, next_before), "a failed call wrote an input");
    return 0;
  }
  if (optional & 8) lol_radius_options_default(&ro);
  const int64_t side = std::max(s.shape.height, s.shape.width);
  const int64_t cap = ro.max_radius >= 0 ? ro.max_radius : side;
  for (int32_t r : radius) {
    require(r >= 0 && r <= cap, "a radius outside [0, cap]", std::to_string(r));
  }

  lol_shape t = s.shape;
  t.layout = s.shape.layout == LOL_LAYOUT_NCHW ? LOL_LAYOUT_NHWC : LOL_LAYOUT_NCHW;
  o.num_threads = o.num_threads == 1 ? 2 : 1;
  const std::vector<float> prev_t = other_layout(prev, s.shape),
                           next_t = other_layout(next, s.shape);
  std::vector<int32_t> radius2(static_cast<size_t>(batch));
  require(lol_light_cone_radius(&o, &ro, &t, prev_t.data(), next_t.data(),
                                mask.empty() ? nullptr : mask.data(), radius2.data()) == LOL_OK,
          "the other layout failed");
  require(radius == radius2, "the other layout or thread count gives other radii");
  return 0;
}
