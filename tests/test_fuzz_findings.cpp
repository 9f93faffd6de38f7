// What the fuzzers (fuzz/) found, kept as tests: each input is rebuilt here from its description,
// and the crashing inputs themselves are in fuzz/corpus/<harness>/regression-*.
#include <lol/lol.h>

#include <gtest/gtest.h>

#include "saved_estimator_bytes.hpp"

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace {

std::vector<uint8_t> Saved(int32_t reference_radius) {
  lol_mask_options o;
  lol_mask_options_default(&o);
  o.reference_radius = reference_radius;
  lol_mask_estimator* e = nullptr;
  EXPECT_EQ(lol_mask_estimator_create(&o, 3, 2, &e), LOL_OK);
  const std::vector<float> prev = {-1, 1, -1, 1, -1, 1}, next = {1, 1, -1, -1, 1, -1};
  const lol_shape s = {1, 1, 3, 2, LOL_LAYOUT_NCHW};
  EXPECT_EQ(lol_mask_estimator_add(e, nullptr, &s, prev.data(), next.data()), LOL_OK);
  size_t size = 0;
  EXPECT_EQ(lol_mask_estimator_save(e, nullptr, 0, &size), LOL_OK);
  std::vector<uint8_t> bytes(size);
  EXPECT_EQ(lol_mask_estimator_save(e, bytes.data(), size, &size), LOL_OK);
  lol_mask_estimator_destroy(e);
  return bytes;
}

// fuzz_mask_load (mode "fix the checksum"): a saved estimator with 1 to 7 bytes inserted before
// the checksum loaded, because the radius histogram's size was compared with the bytes left
// divided by 8. It saved back to other bytes than it was loaded from.
TEST(FuzzFindings, LoadRefusesBytesAfterTheRadiusHistogram) {
  for (int32_t reference_radius : {-1, 1}) {
    const std::vector<uint8_t> saved = Saved(reference_radius);
    lol_mask_estimator* e = nullptr;
    ASSERT_EQ(lol_mask_estimator_load(saved.data(), saved.size(), &e), LOL_OK);
    lol_mask_estimator_destroy(e);
    for (size_t extra = 1; extra <= 9; ++extra) {
      SCOPED_TRACE("r_ref " + std::to_string(reference_radius) + ", " + std::to_string(extra) +
                   " bytes more");
      std::vector<uint8_t> bytes = saved;
      bytes.insert(bytes.end() - 8, extra, 0);
      lol_saved::Reseal(bytes);
      lol_mask_estimator* out = reinterpret_cast<lol_mask_estimator*>(&bytes);
      EXPECT_EQ(lol_mask_estimator_load(bytes.data(), bytes.size(), &out),
                LOL_ERR_INVALID_ARGUMENT);
      EXPECT_EQ(std::string(lol_last_error()),
                "lol_mask_estimator_load: the radius histogram's size does not match the buffer");
      EXPECT_EQ(out, reinterpret_cast<lol_mask_estimator*>(&bytes));
    }
  }
}

// lol_fuzz_operators: lol_dilate_backward on NaN frames (a is not checked) read and wrote outside
// the plane. Van Herk's backward chain starts at -inf with no row and took a value only when it
// was >= its own, which NaN never is, so index -1 reached the backward's scatter. Every seed of
// 1 must land on some pixel of the plane: the routed gradient sums to the number of seeds.
TEST(FuzzFindings, DilateBackwardOfNaNFramesRoutesEverySeedInsideThePlane) {
  const int64_t h = 9, w = 13;
  const lol_shape s = {1, 1, h, w, LOL_LAYOUT_NCHW};
  const std::vector<float> a(static_cast<size_t>(h * w), std::numeric_limits<float>::quiet_NaN());
  const std::vector<float> seeds(a.size(), 1.0f);
  for (const int32_t radius : {3, 5, 8}) {  // van Herk in both passes
    std::vector<float> grad(a.size(), -7.0f);
    ASSERT_EQ(lol_dilate_backward(&s, a.data(), radius, seeds.data(), grad.data()), LOL_OK);
    float total = 0.0f;
    for (const float g : grad)
      total += g;
    EXPECT_EQ(total, static_cast<float>(h * w)) << "radius " << radius;
  }
}

// lol_fuzz_histogram (a 30-minute run): after adds and merges totalling 1 239 296 radii, the
// largest once, quantile(1) returned the second largest. The rank ceil(q n) was taken less a
// forgiveness of 1e-6 q n for q's float rounding, more than a whole rank from n = 10^6 on.
TEST(FuzzFindings, QuantileOneIsTheLargestRadiusOfAMillionAndMore) {
  lol_radius_histogram* h = nullptr;
  ASSERT_EQ(lol_radius_histogram_create(&h), LOL_OK);
  const std::vector<int32_t> many(1'239'295, 26), largest = {1'970'603'532};
  ASSERT_EQ(lol_radius_histogram_add(h, many.data(), static_cast<int64_t>(many.size())), LOL_OK);
  ASSERT_EQ(lol_radius_histogram_add(h, largest.data(), 1), LOL_OK);
  int32_t r = 0;
  ASSERT_EQ(lol_radius_histogram_quantile(h, 1.0f, &r), LOL_OK);
  EXPECT_EQ(r, largest[0]);
  ASSERT_EQ(lol_radius_histogram_quantile(h, 0.999999f, &r), LOL_OK);
  EXPECT_EQ(r, 26) << "ceil(0.999999f n) = n - 1: the 1 239 295th";
  lol_radius_histogram_destroy(h);
}

}  // namespace
