// Sizes whose buffers cannot exist, and counts that would overflow. Every entry point is given
// real (small) buffers with sizes that claim far more: it must refuse before reading a byte of
// them or allocating anything (ASan would see the read), and write nothing.
#include <lol/lol.h>

#include <gtest/gtest.h>

#include "saved_estimator_bytes.hpp"

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace {

constexpr uint32_t kSentinelBits = 0x7fc0dead;
constexpr int64_t k27 = int64_t{1} << 27, k28 = int64_t{1} << 28, k55 = int64_t{1} << 55;

std::vector<float> Sentinels(size_t n) {
  float value;
  std::memcpy(&value, &kSentinelBits, sizeof value);
  return std::vector<float>(n, value);
}

bool Untouched(const std::vector<float>& v) {
  for (float x : v) {
    if (std::memcmp(&x, &kSentinelBits, sizeof x) != 0) return false;
  }
  return true;
}

void ExpectRefused(int status, int expected, const char* api, const std::string& needle) {
  EXPECT_EQ(status, expected) << lol_last_error();
  const std::string message = lol_last_error();
  EXPECT_EQ(message.rfind(std::string(api) + ": ", 0), 0u) << message;
  EXPECT_NE(message.find(needle), std::string::npos) << message;
}

// Tensors of more than 2^56 bytes: no x86-64 process can hold one.
TEST(Limits, TensorsLargerThanAnyAddressSpaceAreRefused) {
  const std::vector<lol_shape> shapes = {
      {k55, 1, 1, 1, LOL_LAYOUT_NCHW},                 // 2^57 bytes
      {1, 1, k28, k28, LOL_LAYOUT_NHWC},               // 2^58 bytes
      {2, 1, k27, k27, LOL_LAYOUT_NCHW},               // 2^57 bytes
      {int64_t{1} << 42, 3, 64, 64, LOL_LAYOUT_NCHW},  // 3 * 2^56 bytes
  };
  const std::vector<float> in(64, 0.5f);
  const std::vector<int32_t> radius(64, 1);
  for (const lol_shape& shape : shapes) {
    SCOPED_TRACE("(" + std::to_string(shape.batch) + ", " + std::to_string(shape.channels) + ", " +
                 std::to_string(shape.height) + ", " + std::to_string(shape.width) + ")");
    const std::string needle = "than memory can address";
    std::vector<float> out = Sentinels(64), out2 = Sentinels(64), out3 = Sentinels(64);
    for (int32_t check_finite : {0, 1}) {
      lol_options o;
      lol_options_default(&o);
      o.check_finite = check_finite;
      ExpectRefused(lol_edges(&o, &shape, in.data(), out.data()), LOL_ERR_SHAPE, "lol_edges",
                    needle);
      ExpectRefused(lol_edges_backward(&o, &shape, in.data(), in.data(), out.data()), LOL_ERR_SHAPE,
                    "lol_edges_backward", needle);
      ExpectRefused(lol_loss(&o, &shape, in.data(), in.data(), nullptr, radius.data(), nullptr,
                             out.data(), out2.data(), out3.data(), out.data() + 1),
                    LOL_ERR_SHAPE, "lol_loss", needle);
      std::vector<int32_t> r(64, INT32_MIN);
      ExpectRefused(
          lol_light_cone_radius(&o, nullptr, &shape, in.data(), in.data(), nullptr, r.data()),
          LOL_ERR_SHAPE, "lol_light_cone_radius", needle);
      EXPECT_EQ(r, std::vector<int32_t>(64, INT32_MIN));
    }
    ExpectRefused(lol_dilate(&shape, in.data(), 3, out.data()), LOL_ERR_SHAPE, "lol_dilate",
                  needle);
    ExpectRefused(lol_dilate_backward(&shape, in.data(), 3, in.data(), out.data()), LOL_ERR_SHAPE,
                  "lol_dilate_backward", needle);
    EXPECT_TRUE(Untouched(out) && Untouched(out2) && Untouched(out3));

    lol_mask_estimator* e = nullptr;
    ASSERT_EQ(lol_mask_estimator_create(nullptr, shape.height, shape.width, &e) == LOL_OK,
              shape.height * shape.width <= 64 * 64);
    if (e != nullptr) {
      ExpectRefused(lol_mask_estimator_add(e, nullptr, &shape, in.data(), in.data()), LOL_ERR_SHAPE,
                    "lol_mask_estimator_add", needle);
      lol_mask_estimator_destroy(e);
    }
  }
}

// A tensor of exactly 2^56 bytes passes the shape check; a workspace for one of its 2^54-pixel
// planes is over the limit and is refused without being allocated, and the input is not read
// (check_finite off). Only the calls whose outputs are small can get here at all: a tensor
// output of that size overlaps any input in the same address space. The outputs lie below the
// inputs, so that they do not overlap the inputs' claimed extent.
TEST(Limits, WorkspacesLargerThanAnyAddressSpaceAreRefused) {
  const lol_shape shape = {1, 1, k27, k27, LOL_LAYOUT_NCHW};
  std::vector<float> memory = Sentinels(128);
  float* out = memory.data();  // loss, emerge, vanish; radius
  const float* in = out + 64;  // pred and prev, prev and next
  const int32_t radius[1] = {2};
  lol_options o;
  lol_options_default(&o);
  o.check_finite = 0;
  ExpectRefused(
      lol_loss(&o, &shape, in, in, nullptr, radius, nullptr, out, out + 1, out + 2, nullptr),
      LOL_ERR_OUT_OF_MEMORY, "lol_loss", "could not allocate a workspace of");
  int32_t* r = reinterpret_cast<int32_t*>(out + 3);
  ExpectRefused(lol_light_cone_radius(&o, nullptr, &shape, in, in, nullptr, r),
                LOL_ERR_OUT_OF_MEMORY, "lol_light_cone_radius",
                "could not allocate a workspace of");
  EXPECT_TRUE(Untouched(memory));
}

TEST(Limits, RadiusCountsNoBufferCanHoldAreRefused) {
  lol_radius_histogram* h = nullptr;
  ASSERT_EQ(lol_radius_histogram_create(&h), LOL_OK);
  const int32_t radii[4] = {1, 2, 3, 4};
  for (int64_t count : {int64_t{1} << 55, int64_t{1} << 62, INT64_MAX}) {
    ExpectRefused(lol_radius_histogram_add(h, radii, count), LOL_ERR_INVALID_ARGUMENT,
                  "lol_radius_histogram_add", "count = " + std::to_string(count));
  }
  int64_t total = -1;
  ASSERT_EQ(lol_radius_histogram_total(h, &total), LOL_OK);
  EXPECT_EQ(total, 0);
  lol_radius_histogram_destroy(h);
}

// ---- Merging counts that would overflow ------------------------------------------------------

using namespace lol_saved;

std::vector<uint8_t> Save(const lol_mask_estimator* e) {
  size_t size = 0;
  EXPECT_EQ(lol_mask_estimator_save(e, nullptr, 0, &size), LOL_OK);
  std::vector<uint8_t> bytes(size);
  EXPECT_EQ(lol_mask_estimator_save(e, bytes.data(), size, &size), LOL_OK);
  return bytes;
}

// A (2, 2) estimator that has seen `transitions` transitions, each an edge event at every pixel
// (and for r_ref = -1 each of radius 0), as its saved form would say.
lol_mask_estimator* Seen(int32_t reference_radius, uint64_t transitions) {
  lol_mask_options o;
  lol_mask_options_default(&o);
  o.reference_radius = reference_radius;
  lol_mask_estimator* e = nullptr;
  EXPECT_EQ(lol_mask_estimator_create(&o, 2, 2, &e), LOL_OK);
  std::vector<uint8_t> bytes = Save(e);
  lol_mask_estimator_destroy(e);
  PutU64(bytes, kAtTransitions, transitions);
  for (size_t p = 0; p < 4; ++p)
    PutU64(bytes, kAtCounts + 8 * p, transitions);
  if (reference_radius < 0) {
    // The radius histogram: one bin (radius 0) holding every transition.
    const size_t at = bytes.size() - 16;
    PutU64(bytes, at, 1);
    bytes.insert(bytes.end() - 8, 8, 0);
    PutU64(bytes, at + 8, transitions);
  }
  Reseal(bytes);
  e = nullptr;
  EXPECT_EQ(lol_mask_estimator_load(bytes.data(), bytes.size(), &e), LOL_OK) << lol_last_error();
  return e;
}

// Found while writing fuzz/fuzz_mask_estimator.cpp: the transition counts were added without a
// check (signed overflow, UB) and, with r_ref = -1, the per-pixel counts were added before the
// radius histogram's merge found the overflow, leaving `into` half merged.
TEST(Limits, MergesWhoseCountsWouldOverflowAreRefusedAndChangeNothing) {
  for (int32_t reference_radius : {2, -1}) {
    SCOPED_TRACE("reference_radius " + std::to_string(reference_radius));
    const uint64_t big = (uint64_t{1} << 62) + 1;
    lol_mask_estimator* into = Seen(reference_radius, big);
    lol_mask_estimator* from = Seen(reference_radius, big);
    ASSERT_NE(into, nullptr);
    ASSERT_NE(from, nullptr);
    const std::vector<uint8_t> before = Save(into);
    ExpectRefused(lol_mask_estimator_merge(into, from), LOL_ERR_INVALID_ARGUMENT,
                  "lol_mask_estimator_merge", "would exceed 2^63 - 1");
    EXPECT_EQ(Save(into), before) << "a refused merge changed the estimator";

    // Just below the limit the merge works.
    lol_mask_estimator* half =
        Seen(reference_radius, (uint64_t{1} << 62) - 2);  // the sum: 2^63 - 1
    ASSERT_EQ(lol_mask_estimator_merge(into, half), LOL_OK) << lol_last_error();
    lol_mask_estimator_destroy(half);
    lol_mask_estimator_destroy(from);
    lol_mask_estimator_destroy(into);
  }
}

}  // namespace
