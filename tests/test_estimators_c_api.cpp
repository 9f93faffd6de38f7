// The estimator part of the C ABI (lol/lol.h, "Data-driven estimators"): lol_light_cone_radius,
// lol_radius_histogram_* and lol_mask_estimator_*, as a C caller sees them. Every rejected call
// must return the documented status, leave a message naming the argument, and write nothing: every
// output starts as a sentinel and is compared bitwise after the call, and a failed create or load
// leaves *out as the sentinel pointer it was. Estimators are compared through their saved bytes.
// lol_mask_estimator_load is fed every truncation and every single-byte flip of real saved
// estimators, each in a std::vector of exactly its size (so that AddressSanitizer sees any read
// past it), and buffers with a recomputed valid checksum whose contents are inconsistent.
#include <lol/lol.h>

#include <gtest/gtest.h>

#include "saved_estimator_bytes.hpp"

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int32_t kInt32Min = std::numeric_limits<int32_t>::min();
constexpr int32_t kInt32Max = std::numeric_limits<int32_t>::max();
constexpr int64_t kInt64Min = std::numeric_limits<int64_t>::min();
constexpr int32_t kSentinelRadius = 0x5eadbeef;   // an int32 output no call here produces
constexpr uint8_t kSentinelByte = 0xA5;           // fills every byte output
constexpr size_t kSentinelSize = 0x5e5e5e5e5e5e;  // a size_t output no call here produces
constexpr uint32_t kSentinelBits = 0x7fc0dead;    // a NaN payload no computation here produces
constexpr int32_t kLayouts[] = {LOL_LAYOUT_NCHW, LOL_LAYOUT_NHWC};

// The value *out must keep after a failed create or load; never dereferenced.
template <class T>
T* SentinelPointer() {
  return reinterpret_cast<T*>(static_cast<uintptr_t>(0x5e17e1000));
}

float SentinelFloat() {
  float value;
  std::memcpy(&value, &kSentinelBits, sizeof value);
  return value;
}

template <class T>
std::vector<uint32_t> BitsOf(const std::vector<T>& values) {
  static_assert(sizeof(T) == sizeof(uint32_t), "32-bit elements only");
  std::vector<uint32_t> bits(values.size());
  if (!values.empty()) std::memcpy(bits.data(), values.data(), values.size() * sizeof(T));
  return bits;
}

std::string Show(float value) {
  if (std::isnan(value)) return "nan";
  return value > 0 ? "inf" : "-inf";
}

// Expects `status` and a message holding every needle (and starting with `prefix`, if given).
void ExpectFailure(int got, int status, const std::vector<std::string>& needles,
                   const std::string& prefix = "") {
  const std::string message = lol_last_error();
  EXPECT_EQ(got, status) << "got \"" << lol_status_string(got) << "\": " << message;
  EXPECT_NE(message, "");
  if (!prefix.empty()) {
    EXPECT_EQ(message.rfind(prefix, 0), 0u) << "\"" << message << "\" should start \"" << prefix;
  }
  for (const std::string& needle : needles) {
    EXPECT_NE(message.find(needle), std::string::npos)
        << "\"" << needle << "\" is not in \"" << message << "\"";
  }
}

// The message FailOnce() leaves in lol_last_error().
constexpr const char* kFailOnceMessage = "lol_radius_histogram_create: out is null";

void ExpectOk(int got) {
  EXPECT_EQ(got, LOL_OK) << lol_status_string(got) << ": " << lol_last_error();
}

// Leaves a known message in lol_last_error(): a success must leave it as it is.
void FailOnce() {
  ASSERT_EQ(lol_radius_histogram_create(nullptr), LOL_ERR_INVALID_ARGUMENT);
  ASSERT_STREQ(lol_last_error(), kFailOnceMessage);
}

// (B, C, H, W) tensors filled with values in [-1, 1] in the given layout, one plane at a time:
// plane(b, c)[i * w + j] is element (b, c, i, j).
std::vector<float> Pack(const std::vector<std::vector<float>>& planes, int64_t b, int64_t c,
                        int64_t h, int64_t w, int32_t layout) {
  std::vector<float> out(static_cast<size_t>(b * c * h * w));
  for (int64_t ib = 0; ib < b; ++ib) {
    for (int64_t ic = 0; ic < c; ++ic) {
      const std::vector<float>& plane = planes[static_cast<size_t>(ib * c + ic)];
      for (int64_t p = 0; p < h * w; ++p) {
        const int64_t at =
            layout == LOL_LAYOUT_NCHW ? (ib * c + ic) * h * w + p : (ib * h * w + p) * c + ic;
        out[static_cast<size_t>(at)] = plane[static_cast<size_t>(p)];
      }
    }
  }
  return out;
}

std::vector<std::vector<float>> RandomPlanes(std::mt19937& rng, int64_t count, int64_t n) {
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  std::vector<std::vector<float>> planes(static_cast<size_t>(count));
  for (auto& plane : planes) {
    plane.resize(static_cast<size_t>(n));
    for (float& v : plane)
      v = value(rng);
  }
  return planes;
}

// ---- Option defaults -------------------------------------------------------------------------

TEST(CEstimatorsOptions, RadiusOptionsDefaultFillsTheDocumentedValues) {
  lol_radius_options o;
  std::memset(&o, 0xAB, sizeof o);  // every field must be written
  lol_radius_options_default(&o);
  EXPECT_EQ(o.struct_size, sizeof(lol_radius_options));
  EXPECT_EQ(o.quantile, 1.0f);
  EXPECT_EQ(o.mask_threshold, 0.5f);
  EXPECT_EQ(o.symmetric, 0);
  EXPECT_EQ(o.max_radius, -1);
  lol_radius_options_default(nullptr);
}

TEST(CEstimatorsOptions, MaskOptionsDefaultFillsTheDocumentedValues) {
  lol_mask_options o;
  std::memset(&o, 0xAB, sizeof o);
  lol_mask_options_default(&o);
  EXPECT_EQ(o.struct_size, sizeof(lol_mask_options));
  EXPECT_EQ(o.reference_radius, -1);
  EXPECT_EQ(o.reference_quantile, 0.9f);
  EXPECT_EQ(o.rate_lo, 0.02f);
  EXPECT_EQ(o.rate_hi, 0.15f);
  EXPECT_EQ(o.min_value, 0.0f);
  EXPECT_EQ(o.min_count, 8);
  lol_mask_options_default(nullptr);
}

// ---- lol_light_cone_radius -------------------------------------------------------------------

// (B, C, H, W) = (2, 3, 5, 7): small, and no two sizes equal.
constexpr int64_t kBatch = 2, kChannels = 3, kHeight = 5, kWidth = 7;
constexpr int64_t kCount = kBatch * kChannels * kHeight * kWidth;
constexpr int64_t kPlane = kHeight * kWidth;

// The arguments of one lol_light_cone_radius call, each good until a case breaks one. The *_arg
// pointers are what the call receives. Points into itself: not copyable.
struct RadiusArgs {
  explicit RadiusArgs(int32_t layout) {
    lol_options_default(&options);
    lol_radius_options_default(&radius_options);
    shape = {kBatch, kChannels, kHeight, kWidth, layout};
    prev.resize(kCount);
    next.resize(kCount);
    for (int64_t k = 0; k < kCount; ++k) {
      prev[k] = std::sin(0.37f * static_cast<float>(k));
      next[k] = std::cos(0.91f * static_cast<float>(k));
    }
    mask.resize(kPlane);
    for (int64_t p = 0; p < kPlane; ++p)
      mask[p] = static_cast<float>(p % 5) / 4.0f;
    radius.assign(kBatch, kSentinelRadius);
    prev_arg = prev.data();
    next_arg = next.data();
    mask_arg = mask.data();
    radius_arg = radius.data();
  }
  RadiusArgs(const RadiusArgs&) = delete;
  RadiusArgs& operator=(const RadiusArgs&) = delete;

  int Call() const {
    return lol_light_cone_radius(options_arg, radius_options_arg, shape_arg, prev_arg, next_arg,
                                 mask_arg, radius_arg);
  }
  std::vector<uint32_t> InputBits() const {
    std::vector<uint32_t> bits = BitsOf(prev), n = BitsOf(next), m = BitsOf(mask);
    bits.resize(kCount);  // prev's storage may hold the radius output after its kCount elements
    bits.insert(bits.end(), n.begin(), n.end());
    bits.insert(bits.end(), m.begin(), m.end());
    return bits;
  }

  lol_options options;
  lol_radius_options radius_options;
  lol_shape shape;
  std::vector<float> prev, next, mask;
  std::vector<int32_t> radius;

  const lol_options* options_arg = &options;
  const lol_radius_options* radius_options_arg = &radius_options;
  const lol_shape* shape_arg = &shape;
  const float* prev_arg;
  const float* next_arg;
  const float* mask_arg;
  int32_t* radius_arg;
};

struct RadiusCase {
  std::string name;
  std::function<void(RadiusArgs&)> mutate;
  int status;
  std::vector<std::string> needles;
};

void RunRadiusCases(const std::vector<RadiusCase>& cases) {
  for (int32_t layout : kLayouts) {
    for (const RadiusCase& c : cases) {
      SCOPED_TRACE("layout " + std::to_string(layout) + ": " + c.name);
      RadiusArgs args(layout);
      c.mutate(args);
      const std::vector<uint32_t> before = args.InputBits();
      FailOnce();
      const int got = args.Call();
      EXPECT_EQ(args.InputBits(), before) << "an input was written";
      if (c.status == LOL_OK) {
        ExpectOk(got);
        EXPECT_STREQ(lol_last_error(), kFailOnceMessage) << "a success leaves the message";
        const int32_t cap = args.radius_options.max_radius >= 0 ? args.radius_options.max_radius
                                                                : static_cast<int32_t>(kWidth);
        for (int64_t b = 0; b < kBatch; ++b) {
          const int32_t r = args.radius_arg[b];
          EXPECT_NE(r, kSentinelRadius) << "radius was not written";
          EXPECT_GE(r, 0);
          EXPECT_LE(r, cap);
        }
      } else {
        ExpectFailure(got, c.status, c.needles, "lol_light_cone_radius: ");
        EXPECT_EQ(args.radius, std::vector<int32_t>(kBatch, kSentinelRadius))
            << "radius was written";
      }
    }
  }
}

RadiusCase BadSizes(int64_t batch, int64_t channels, int64_t height, int64_t width,
                    const std::string& needle) {
  return {"sizes (" + std::to_string(batch) + ", " + std::to_string(channels) + ", " +
              std::to_string(height) + ", " + std::to_string(width) + ")",
          [=](RadiusArgs& a) {
            a.shape = {batch, channels, height, width, a.shape.layout};
          },
          LOL_ERR_SHAPE,
          {needle}};
}

template <class T>
RadiusCase BadRadiusOption(T lol_radius_options::*field, T value, const std::string& shown) {
  return {shown,
          [=](RadiusArgs& a) { a.radius_options.*field = value; },
          LOL_ERR_INVALID_ARGUMENT,
          {shown + ","}};
}

std::function<void(RadiusArgs&)> SetRadiusInput(std::vector<float> RadiusArgs::*buffer,
                                                int64_t index, float value, int32_t finite) {
  return [=](RadiusArgs& a) {
    a.options.check_finite = finite;
    (a.*buffer)[static_cast<size_t>(index)] = value;
  };
}

TEST(CEstimatorsLightCone, GoodInputSucceedsInBothLayouts) {
  RunRadiusCases({
      {"the defaults", [](RadiusArgs&) {}, LOL_OK, {}},
      {"options NULL", [](RadiusArgs& a) { a.options_arg = nullptr; }, LOL_OK, {}},
      {"radius_options NULL", [](RadiusArgs& a) { a.radius_options_arg = nullptr; }, LOL_OK, {}},
      {"mask NULL", [](RadiusArgs& a) { a.mask_arg = nullptr; }, LOL_OK, {}},
      {"every optional pointer NULL",
       [](RadiusArgs& a) {
         a.options_arg = nullptr;
         a.radius_options_arg = nullptr;
         a.mask_arg = nullptr;
       },
       LOL_OK,
       {}},
      {"quantile tiny, threshold 0, symmetric",
       [](RadiusArgs& a) {
         a.radius_options.quantile = 1e-6f;
         a.radius_options.mask_threshold = 0.0f;
         a.radius_options.symmetric = 1;
       },
       LOL_OK,
       {}},
      {"threshold 1, max_radius 0",
       [](RadiusArgs& a) {
         a.radius_options.mask_threshold = 1.0f;
         a.radius_options.max_radius = 0;
       },
       LOL_OK,
       {}},
      {"max_radius 3, one thread",
       [](RadiusArgs& a) {
         a.radius_options.max_radius = 3;
         a.options.num_threads = 1;
       },
       LOL_OK,
       {}},
      {"mask exactly 0 and 1",
       [](RadiusArgs& a) {
         a.mask[0] = 0.0f;
         a.mask[1] = 1.0f;
       },
       LOL_OK,
       {}},
      {"NaN and Inf in prev and next, unchecked",
       [](RadiusArgs& a) {
         a.options.check_finite = 0;
         a.prev[3] = kNaN;
         a.next[17] = kInf;
         a.next[18] = -kInf;
       },
       LOL_OK,
       {}},
      {"radius right after prev ends is not an overlap",
       [](RadiusArgs& a) {
         a.prev.resize(kCount + kBatch);  // room for radius after prev's kCount elements
         a.prev_arg = a.prev.data();
         a.radius_arg = reinterpret_cast<int32_t*>(a.prev.data() + kCount);
         std::fill(a.radius_arg, a.radius_arg + kBatch, kSentinelRadius);
       },
       LOL_OK,
       {}},
  });
}

TEST(CEstimatorsLightCone, NullPointersAreRejected) {
  constexpr int kBad = LOL_ERR_INVALID_ARGUMENT;
  RunRadiusCases({
      {"shape NULL", [](RadiusArgs& a) { a.shape_arg = nullptr; }, kBad, {"shape is null"}},
      {"prev NULL", [](RadiusArgs& a) { a.prev_arg = nullptr; }, kBad, {"prev is null"}},
      {"next NULL", [](RadiusArgs& a) { a.next_arg = nullptr; }, kBad, {"next is null"}},
      {"radius NULL", [](RadiusArgs& a) { a.radius_arg = nullptr; }, kBad, {"radius is null"}},
  });
}

TEST(CEstimatorsLightCone, BadShapesAreRejected) {
  constexpr int64_t k20 = int64_t{1} << 20, k31 = int64_t{1} << 31, k62 = int64_t{1} << 62;
  const std::string all20 = std::to_string(k20);
  RunRadiusCases({
      BadSizes(0, 3, 5, 7, "shape.batch = 0"),
      BadSizes(-1, 3, 5, 7, "shape.batch = -1"),
      BadSizes(kInt64Min, 3, 5, 7, "shape.batch = " + std::to_string(kInt64Min)),
      BadSizes(2, 0, 5, 7, "shape.channels = 0"),
      BadSizes(2, 3, 0, 7, "shape.height = 0"),
      BadSizes(2, 3, -2, 7, "shape.height = -2"),
      BadSizes(2, 3, 5, 0, "shape.width = 0"),
      BadSizes(2, 3, 5, -7, "shape.width = -7"),
      BadSizes(k20, k20, k20, k20, "(" + all20 + ", " + all20 + ", " + all20 + ", " + all20 + ")"),
      BadSizes(k62, 1, 1, 1, "(" + std::to_string(k62) + ", 1, 1, 1)"),
      BadSizes(1, 1, k31, 1, "shape.height = 2147483648"),
      BadSizes(1, 1, 1, k31, "shape.width = 2147483648"),
      {"layout 2",
       [](RadiusArgs& a) { a.shape.layout = 2; },
       LOL_ERR_INVALID_ARGUMENT,
       {"layout = 2"}},
      {"layout -1",
       [](RadiusArgs& a) { a.shape.layout = -1; },
       LOL_ERR_INVALID_ARGUMENT,
       {"layout = -1"}},
  });
}

TEST(CEstimatorsLightCone, BadOptionsAreRejected) {
  const auto size = static_cast<uint32_t>(sizeof(lol_radius_options));
  const std::string options_size = std::to_string(sizeof(lol_options));
  RunRadiusCases({
      {"options->struct_size 0",
       [](RadiusArgs& a) { a.options.struct_size = 0; },
       LOL_ERR_INVALID_ARGUMENT,
       {"options->struct_size = 0", "sizeof(lol_options) = " + options_size}},
      {"options->struct_size + 4",
       [](RadiusArgs& a) { a.options.struct_size += 4; },
       LOL_ERR_INVALID_ARGUMENT,
       {"options->struct_size = " + std::to_string(sizeof(lol_options) + 4)}},
      {"an edge option out of range",
       [](RadiusArgs& a) { a.options.edge_threshold = 1.0f; },
       LOL_ERR_INVALID_ARGUMENT,
       {"options.edge_threshold = 1"}},
      {"check_finite 2",
       [](RadiusArgs& a) { a.options.check_finite = 2; },
       LOL_ERR_INVALID_ARGUMENT,
       {"options->check_finite = 2"}},
      BadRadiusOption(&lol_radius_options::struct_size, 0u, "radius_options->struct_size = 0"),
      BadRadiusOption(&lol_radius_options::struct_size, size - 1,
                      "radius_options->struct_size = " + std::to_string(size - 1)),
      BadRadiusOption(&lol_radius_options::struct_size, size + 4,
                      "radius_options->struct_size = " + std::to_string(size + 4)),
      {"radius_options->struct_size names the expected size",
       [](RadiusArgs& a) { a.radius_options.struct_size = 1; },
       LOL_ERR_INVALID_ARGUMENT,
       {"must be sizeof(lol_radius_options) = " + std::to_string(size)}},
      BadRadiusOption(&lol_radius_options::quantile, 0.0f, "radius_options.quantile = 0"),
      BadRadiusOption(&lol_radius_options::quantile, -1.0f, "radius_options.quantile = -1"),
      BadRadiusOption(&lol_radius_options::quantile, 1.5f, "radius_options.quantile = 1.5"),
      BadRadiusOption(&lol_radius_options::quantile, kNaN, "radius_options.quantile = nan"),
      BadRadiusOption(&lol_radius_options::quantile, kInf, "radius_options.quantile = inf"),
      BadRadiusOption(&lol_radius_options::mask_threshold, -0.5f,
                      "radius_options.mask_threshold = -0.5"),
      BadRadiusOption(&lol_radius_options::mask_threshold, 1.5f,
                      "radius_options.mask_threshold = 1.5"),
      BadRadiusOption(&lol_radius_options::mask_threshold, kNaN,
                      "radius_options.mask_threshold = nan"),
      BadRadiusOption(&lol_radius_options::max_radius, -2, "radius_options.max_radius = -2"),
      BadRadiusOption(&lol_radius_options::max_radius, kInt32Min,
                      "radius_options.max_radius = " + std::to_string(kInt32Min)),
      BadRadiusOption(&lol_radius_options::symmetric, 2, "radius_options->symmetric = 2"),
      BadRadiusOption(&lol_radius_options::symmetric, -1, "radius_options->symmetric = -1"),
  });
}

TEST(CEstimatorsLightCone, BadValuesAreRejected) {
  constexpr int kBad = LOL_ERR_INVALID_ARGUMENT;
  std::vector<RadiusCase> cases = {
      {"mask -0.1", SetRadiusInput(&RadiusArgs::mask, 4, -0.1f, 1), kBad, {"mask[4] = -0.1"}},
      {"mask 1.5", SetRadiusInput(&RadiusArgs::mask, 4, 1.5f, 1), kBad, {"mask[4] = 1.5"}},
      {"mask NaN, checked",
       SetRadiusInput(&RadiusArgs::mask, 4, kNaN, 1),
       LOL_ERR_NONFINITE,
       {"mask[4] = nan"}},
      {"mask NaN, unchecked",
       SetRadiusInput(&RadiusArgs::mask, 4, kNaN, 0),
       kBad,
       {"mask[4] = nan"}},
      {"mask Inf, unchecked",
       SetRadiusInput(&RadiusArgs::mask, 4, kInf, 0),
       kBad,
       {"mask[4] = inf"}},
      {"the first of two NaNs is named",
       [](RadiusArgs& a) { a.prev[kCount - 1] = a.prev[3] = kNaN; },
       LOL_ERR_NONFINITE,
       {"prev[3] = nan"}},
      {"radius over prev",
       [](RadiusArgs& a) { a.radius_arg = reinterpret_cast<int32_t*>(a.prev.data() + 5); },
       kBad,
       {"radius overlaps the input prev"}},
      {"radius over next",
       [](RadiusArgs& a) { a.radius_arg = reinterpret_cast<int32_t*>(a.next.data()); },
       kBad,
       {"radius overlaps the input next"}},
      {"radius over mask",
       [](RadiusArgs& a) { a.radius_arg = reinterpret_cast<int32_t*>(a.mask.data() + 1); },
       kBad,
       {"radius overlaps the input mask"}},
  };
  for (float bad : {kNaN, kInf, -kInf}) {
    const std::string v = Show(bad);
    cases.push_back({"prev " + v,
                     SetRadiusInput(&RadiusArgs::prev, 17, bad, 1),
                     LOL_ERR_NONFINITE,
                     {"prev[17] = " + v}});
    cases.push_back({"next " + v,
                     SetRadiusInput(&RadiusArgs::next, kCount - 1, bad, 1),
                     LOL_ERR_NONFINITE,
                     {"next[" + std::to_string(kCount - 1) + "] = " + v}});
  }
  RunRadiusCases(cases);
}

// A full-contrast rectangle (value 1 on -1) at (top, left), 5 x 6, in an (h, w) plane.
std::vector<float> Rectangle(int64_t h, int64_t w, int64_t top, int64_t left) {
  std::vector<float> plane(static_cast<size_t>(h * w), -1.0f);
  for (int64_t i = top; i < top + 5; ++i) {
    for (int64_t j = left; j < left + 6; ++j)
      plane[static_cast<size_t>(i * w + j)] = 1.0f;
  }
  return plane;
}

TEST(CEstimatorsLightCone, KnownRadiiInBothLayouts) {
  constexpr int64_t h = 16, w = 18;
  const std::vector<float> flat(h * w, 0.2f), still = Rectangle(h, w, 5, 6);
  // Batch entries: rectangle moved by (0, 2), (3, -1), (0, 0), appearing from nothing, vanishing.
  // Channel 1 holds the rectangle still: the radius is the maximum over channels.
  const std::vector<std::vector<float>> prev = {still, still, still, still, still,
                                                still, flat,  still, still, still};
  const std::vector<std::vector<float>> next = {Rectangle(h, w, 5, 8),
                                                still,
                                                Rectangle(h, w, 8, 5),
                                                still,
                                                still,
                                                still,
                                                still,
                                                still,
                                                flat,
                                                still};
  constexpr int64_t b = 5, c = 2;
  for (int32_t layout : kLayouts) {
    SCOPED_TRACE("layout " + std::to_string(layout));
    const std::vector<float> p = Pack(prev, b, c, h, w, layout), n = Pack(next, b, c, h, w, layout);
    const lol_shape shape = {b, c, h, w, layout};
    std::vector<int32_t> radius(b, kSentinelRadius);
    ExpectOk(lol_light_cone_radius(nullptr, nullptr, &shape, p.data(), n.data(), nullptr,
                                   radius.data()));
    EXPECT_EQ(radius, (std::vector<int32_t>{2, 3, 0, 18, 0})) << "18 = max(H, W): the cap";

    lol_radius_options ro;
    lol_radius_options_default(&ro);
    ro.max_radius = 2;
    ro.symmetric = 1;
    ExpectOk(
        lol_light_cone_radius(nullptr, &ro, &shape, p.data(), n.data(), nullptr, radius.data()));
    EXPECT_EQ(radius, (std::vector<int32_t>{2, 2, 0, 2, 2})) << "capped at 2; vanishing counts";

    // A mask of zeros leaves nothing constrained.
    const std::vector<float> zeros(h * w, 0.0f);
    ExpectOk(lol_light_cone_radius(nullptr, nullptr, &shape, p.data(), n.data(), zeros.data(),
                                   radius.data()));
    EXPECT_EQ(radius, std::vector<int32_t>(b, 0));
  }
}

TEST(CEstimatorsLightCone, LayoutsNullOptionsAndThreadsAgree) {
  std::mt19937 rng(7);
  constexpr int64_t b = 3, c = 2, h = 9, w = 11;
  const auto prev = RandomPlanes(rng, b * c, h * w), next = RandomPlanes(rng, b * c, h * w);
  std::vector<int32_t> reference;
  for (int32_t layout : kLayouts) {
    for (int32_t threads : {0, 1, 3}) {
      SCOPED_TRACE("layout " + std::to_string(layout) + ", threads " + std::to_string(threads));
      const std::vector<float> p = Pack(prev, b, c, h, w, layout),
                               n = Pack(next, b, c, h, w, layout);
      const lol_shape shape = {b, c, h, w, layout};
      lol_options o;
      lol_options_default(&o);
      o.num_threads = threads;
      lol_radius_options ro;
      lol_radius_options_default(&ro);
      std::vector<int32_t> with_options(b, kSentinelRadius), with_null(b, kSentinelRadius);
      ExpectOk(
          lol_light_cone_radius(&o, &ro, &shape, p.data(), n.data(), nullptr, with_options.data()));
      ExpectOk(lol_light_cone_radius(threads == 0 ? nullptr : &o, nullptr, &shape, p.data(),
                                     n.data(), nullptr, with_null.data()));
      EXPECT_EQ(with_options, with_null);
      if (reference.empty()) reference = with_options;
      EXPECT_EQ(with_options, reference);
    }
  }
}

// ---- lol_radius_histogram --------------------------------------------------------------------

struct Histogram {
  Histogram() { EXPECT_EQ(lol_radius_histogram_create(&handle), LOL_OK) << lol_last_error(); }
  ~Histogram() { lol_radius_histogram_destroy(handle); }
  Histogram(const Histogram&) = delete;
  Histogram& operator=(const Histogram&) = delete;

  void Add(const std::vector<int32_t>& radii) {
    ExpectOk(lol_radius_histogram_add(handle, radii.data(), static_cast<int64_t>(radii.size())));
  }
  int64_t Total() const {
    int64_t total = -1;
    EXPECT_EQ(lol_radius_histogram_total(handle, &total), LOL_OK) << lol_last_error();
    return total;
  }
  int32_t Quantile(float q) const {
    int32_t r = kSentinelRadius;
    EXPECT_EQ(lol_radius_histogram_quantile(handle, q, &r), LOL_OK) << lol_last_error();
    return r;
  }
  // Every quantile this file looks at, and the total: equal fingerprints, equal histograms.
  std::vector<int64_t> Fingerprint() const {
    std::vector<int64_t> f = {Total()};
    for (float q : {1e-6f, 0.1f, 0.2f, 0.25f, 0.3f, 0.4f, 0.5f, 0.6f, 0.75f, 0.8f, 0.9f, 1.0f}) {
      f.push_back(Quantile(q));
    }
    return f;
  }

  lol_radius_histogram* handle = nullptr;
};

TEST(CEstimatorsHistogram, CreateAndDestroy) {
  FailOnce();
  ExpectFailure(lol_radius_histogram_create(nullptr), LOL_ERR_INVALID_ARGUMENT, {"out is null"},
                "lol_radius_histogram_create: ");
  lol_radius_histogram* h = SentinelPointer<lol_radius_histogram>();
  ExpectOk(lol_radius_histogram_create(&h));
  ASSERT_NE(h, SentinelPointer<lol_radius_histogram>());
  ASSERT_NE(h, nullptr);
  int64_t total = -1;
  ExpectOk(lol_radius_histogram_total(h, &total));
  EXPECT_EQ(total, 0);
  int32_t r = kSentinelRadius;
  ExpectOk(lol_radius_histogram_quantile(h, 0.5f, &r));
  EXPECT_EQ(r, 0) << "0 when empty";
  lol_radius_histogram_destroy(h);
  lol_radius_histogram_destroy(nullptr);
}

TEST(CEstimatorsHistogram, QuantilesByHand) {
  Histogram a;
  a.Add({3, 0, 7, 3, 1});  // sorted 0 1 3 3 7
  EXPECT_EQ(a.Total(), 5);
  const std::vector<std::pair<float, int32_t>> expected_a = {
      {1.0f, 7},  {0.2f, 0},   // ceil(0.2 * 5) = 1: the smallest
      {0.4f, 1},  {0.5f, 3},   // ceil(2.5) = 3
      {0.8f, 3},  {0.81f, 7},  // ceil(4.05) = 5
      {1e-7f, 0}, {0.6f, 3},
  };
  for (const auto& [q, r] : expected_a)
    EXPECT_EQ(a.Quantile(q), r) << "q = " << q;

  Histogram b;
  ExpectOk(lol_radius_histogram_add(b.handle, nullptr, 0));  // count 0: radii may be NULL
  EXPECT_EQ(b.Total(), 0);
  b.Add({});
  b.Add({10, 10, 2});
  ExpectOk(lol_radius_histogram_merge(b.handle, a.handle));  // sorted 0 1 2 3 3 7 10 10
  EXPECT_EQ(b.Total(), 8);
  const std::vector<std::pair<float, int32_t>> expected_b = {
      {0.5f, 3}, {0.75f, 7}, {0.875f, 10}, {0.3f, 2}, {1.0f, 10}, {0.125f, 0}, {0.25f, 1},
  };
  for (const auto& [q, r] : expected_b)
    EXPECT_EQ(b.Quantile(q), r) << "q = " << q;
  EXPECT_EQ(a.Total(), 5) << "merge does not change `from`";
  EXPECT_EQ(a.Quantile(1.0f), 7);

  // Merging an empty histogram changes nothing; merging into an empty one copies.
  Histogram empty, copy;
  const std::vector<int64_t> before = a.Fingerprint();
  ExpectOk(lol_radius_histogram_merge(a.handle, empty.handle));
  EXPECT_EQ(a.Fingerprint(), before);
  ExpectOk(lol_radius_histogram_merge(copy.handle, a.handle));
  EXPECT_EQ(copy.Fingerprint(), before);

  // ceil(q n) forgives q's float rounding: 0.3f * 10 = 3.0000001 means the 3rd smallest.
  Histogram tens;
  tens.Add({9, 8, 7, 6, 5, 4, 3, 2, 1, 0});
  EXPECT_EQ(tens.Quantile(0.1f), 0);
  EXPECT_EQ(tens.Quantile(0.3f), 2);
  EXPECT_EQ(tens.Quantile(0.7f), 6);
  EXPECT_EQ(tens.Quantile(0.9f), 8);
  EXPECT_EQ(tens.Quantile(0.91f), 9);

  // Many equal radii, then one far one.
  Histogram many;
  many.Add(std::vector<int32_t>(999, 4));
  many.Add({1000});
  EXPECT_EQ(many.Total(), 1000);
  EXPECT_EQ(many.Quantile(0.999f), 4);
  EXPECT_EQ(many.Quantile(1.0f), 1000);
}

TEST(CEstimatorsHistogram, BadAddLeavesTheHistogramUnchanged) {
  constexpr int kBad = LOL_ERR_INVALID_ARGUMENT;
  const std::vector<int32_t> good = {1, 2, 3};
  const std::vector<int32_t> negative = {4, 5, -3, 6};
  const std::vector<int32_t> most_negative = {kInt32Min};
  struct AddCase {
    std::string name;
    bool null_handle;
    const int32_t* radii;
    int64_t count;
    std::vector<std::string> needles;
  };
  const std::vector<AddCase> cases = {
      {"histogram NULL", true, good.data(), 3, {"histogram is null"}},
      {"radii NULL, count 3", false, nullptr, 3, {"radii is null"}},
      {"radii NULL, count 1", false, nullptr, 1, {"radii is null"}},
      {"count -1", false, good.data(), -1, {"count = -1"}},
      {"count INT64_MIN", false, good.data(), kInt64Min, {"count = " + std::to_string(kInt64Min)}},
      {"a negative radius after good ones", false, negative.data(), 4, {"radii[2] = -3"}},
      {"INT32_MIN", false, most_negative.data(), 1, {"radii[0] = " + std::to_string(kInt32Min)}},
  };
  for (const AddCase& c : cases) {
    SCOPED_TRACE(c.name);
    Histogram h;
    h.Add({0, 2, 2, 9});
    const std::vector<int64_t> before = h.Fingerprint();
    ExpectFailure(lol_radius_histogram_add(c.null_handle ? nullptr : h.handle, c.radii, c.count),
                  kBad, c.needles);
    EXPECT_EQ(h.Fingerprint(), before) << "a failed add changed the histogram";
  }
}

TEST(CEstimatorsHistogram, BadMergeQuantileAndTotal) {
  constexpr int kBad = LOL_ERR_INVALID_ARGUMENT;
  Histogram a, b;
  a.Add({1, 5});
  b.Add({2});
  const std::vector<int64_t> a_before = a.Fingerprint(), b_before = b.Fingerprint();
  ExpectFailure(lol_radius_histogram_merge(nullptr, b.handle), kBad, {"into is null"},
                "lol_radius_histogram_merge: ");
  ExpectFailure(lol_radius_histogram_merge(a.handle, nullptr), kBad, {"from is null"},
                "lol_radius_histogram_merge: ");
  ExpectFailure(lol_radius_histogram_merge(nullptr, nullptr), kBad, {"is null"},
                "lol_radius_histogram_merge: ");
  ExpectFailure(lol_radius_histogram_merge(a.handle, a.handle), kBad, {"same histogram"},
                "lol_radius_histogram_merge: ");
  EXPECT_EQ(a.Fingerprint(), a_before);
  EXPECT_EQ(b.Fingerprint(), b_before);

  const std::vector<std::pair<float, std::string>> bad_q = {
      {0.0f, "q = 0"},
      {-0.5f, "q = -0.5"},
      {1.5f, "q = 1.5"},
      {kNaN, "q = nan"},
      {kInf, "q = inf"},
      {-kInf, "q = -inf"},
      {1.0000001f, "q = 1.00000012"},
  };
  for (const auto& [q, shown] : bad_q) {
    SCOPED_TRACE(shown);
    int32_t r = kSentinelRadius;
    ExpectFailure(lol_radius_histogram_quantile(a.handle, q, &r), kBad, {shown + ", "},
                  "lol_radius_histogram_quantile: ");
    EXPECT_EQ(r, kSentinelRadius);
  }
  int32_t r = kSentinelRadius;
  ExpectFailure(lol_radius_histogram_quantile(nullptr, 0.5f, &r), kBad, {"histogram is null"},
                "lol_radius_histogram_quantile: ");
  EXPECT_EQ(r, kSentinelRadius);
  ExpectFailure(lol_radius_histogram_quantile(a.handle, 0.5f, nullptr), kBad, {"radius is null"},
                "lol_radius_histogram_quantile: ");

  int64_t total = -77;
  ExpectFailure(lol_radius_histogram_total(a.handle, nullptr), kBad, {"total is null"},
                "lol_radius_histogram_total: ");
  ExpectFailure(lol_radius_histogram_total(nullptr, &total), kBad, {"histogram is null"},
                "lol_radius_histogram_total: ");
  EXPECT_EQ(total, -77);
  EXPECT_EQ(a.Fingerprint(), a_before);
}

// ---- lol_mask_estimator: create --------------------------------------------------------------

constexpr int64_t kMaskH = 9, kMaskW = 11;

struct CreateCase {
  std::string name;
  std::function<void(lol_mask_options&)> mutate;
  int64_t height, width;
  int status;
  std::vector<std::string> needles;
};

template <class T>
CreateCase BadMaskOption(T lol_mask_options::*field, T value, const std::string& shown) {
  return {shown,
          [=](lol_mask_options& o) { o.*field = value; },
          kMaskH,
          kMaskW,
          LOL_ERR_INVALID_ARGUMENT,
          {shown}};
}

TEST(CEstimatorsMaskCreate, BadArgumentsLeaveOutUntouched) {
  constexpr int64_t k31 = int64_t{1} << 31, k30 = int64_t{1} << 30;
  const auto size = static_cast<uint32_t>(sizeof(lol_mask_options));
  const auto keep = [](lol_mask_options&) {};
  using O = lol_mask_options;
  const std::vector<CreateCase> cases = {
      {"height 0", keep, 0, kMaskW, LOL_ERR_SHAPE, {"height = 0"}},
      {"height -1", keep, -1, kMaskW, LOL_ERR_SHAPE, {"height = -1"}},
      {"width 0", keep, kMaskH, 0, LOL_ERR_SHAPE, {"width = 0"}},
      {"width -5", keep, kMaskH, -5, LOL_ERR_SHAPE, {"width = -5"}},
      {"both INT64_MIN", keep, kInt64Min, kInt64Min, LOL_ERR_SHAPE, {"height = "}},
      {"height 2^31", keep, k31, 1, LOL_ERR_SHAPE, {"height = 2147483648"}},
      {"width 2^31", keep, 1, k31, LOL_ERR_SHAPE, {"width = 2147483648"}},
      {"counts too large", keep, k30, k30, LOL_ERR_SHAPE, {std::to_string(k30)}},
      BadMaskOption(&O::struct_size, 0u, "mask_options->struct_size = 0"),
      BadMaskOption(&O::struct_size, size + 8,
                    "mask_options->struct_size = " + std::to_string(size + 8)),
      BadMaskOption(&O::struct_size, size - 4,
                    "sizeof(lol_mask_options) = " + std::to_string(size)),
      BadMaskOption(&O::reference_radius, -2, "mask_options.reference_radius = -2"),
      BadMaskOption(&O::reference_radius, kInt32Min,
                    "mask_options.reference_radius = " + std::to_string(kInt32Min)),
      BadMaskOption(&O::reference_quantile, 0.0f, "mask_options.reference_quantile = 0"),
      BadMaskOption(&O::reference_quantile, -0.5f, "mask_options.reference_quantile = -0.5"),
      BadMaskOption(&O::reference_quantile, 1.5f, "mask_options.reference_quantile = 1.5"),
      BadMaskOption(&O::reference_quantile, kNaN, "mask_options.reference_quantile = nan"),
      {"rate_lo == rate_hi",
       [](O& o) { o.rate_lo = o.rate_hi = 0.1f; },
       kMaskH,
       kMaskW,
       LOL_ERR_INVALID_ARGUMENT,
       {"rate_lo = 0.100000001", "rate_hi = 0.100000001"}},
      {"rate_lo > rate_hi",
       [](O& o) {
         o.rate_lo = 0.5f;
         o.rate_hi = 0.25f;
       },
       kMaskH,
       kMaskW,
       LOL_ERR_INVALID_ARGUMENT,
       {"rate_lo = 0.5", "rate_hi = 0.25"}},
      BadMaskOption(&O::rate_lo, -0.01f, "rate_lo = -0.00999999978"),
      BadMaskOption(&O::rate_lo, kNaN, "rate_lo = nan"),
      BadMaskOption(&O::rate_hi, 1.5f, "rate_hi = 1.5"),
      BadMaskOption(&O::rate_hi, kNaN, "rate_hi = nan"),
      BadMaskOption(&O::min_value, -0.1f, "mask_options.min_value = -0.100000001"),
      BadMaskOption(&O::min_value, 1.5f, "mask_options.min_value = 1.5"),
      BadMaskOption(&O::min_value, kNaN, "mask_options.min_value = nan"),
      BadMaskOption(&O::min_count, int64_t{-1}, "mask_options.min_count = -1"),
      BadMaskOption(&O::min_count, kInt64Min,
                    "mask_options.min_count = " + std::to_string(kInt64Min)),
  };
  for (const CreateCase& c : cases) {
    SCOPED_TRACE(c.name);
    lol_mask_options o;
    lol_mask_options_default(&o);
    c.mutate(o);
    lol_mask_estimator* out = SentinelPointer<lol_mask_estimator>();
    ExpectFailure(lol_mask_estimator_create(&o, c.height, c.width, &out), c.status, c.needles);
    EXPECT_EQ(out, SentinelPointer<lol_mask_estimator>()) << "*out was written";
  }
  ExpectFailure(lol_mask_estimator_create(nullptr, kMaskH, kMaskW, nullptr),
                LOL_ERR_INVALID_ARGUMENT, {"out is null"}, "lol_mask_estimator_create: ");
}

TEST(CEstimatorsMaskCreate, GoodArgumentsAtTheirLimits) {
  const std::vector<std::function<void(lol_mask_options&)>> cases = {
      [](lol_mask_options&) {},
      [](lol_mask_options& o) { o.reference_radius = 0; },
      [](lol_mask_options& o) { o.reference_radius = kInt32Max; },
      [](lol_mask_options& o) {
        o.reference_quantile = 1.0f;
        o.rate_lo = 0.0f;
        o.rate_hi = 1.0f;
        o.min_value = 1.0f;
        o.min_count = 0;
      },
      [](lol_mask_options& o) {
        o.reference_quantile = 1e-9f;
        o.min_count = std::numeric_limits<int64_t>::max();
      },
  };
  for (size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE("case " + std::to_string(k));
    lol_mask_options o;
    lol_mask_options_default(&o);
    cases[k](o);
    for (const auto& [h, w] : {std::pair<int64_t, int64_t>{1, 1}, {kMaskH, kMaskW}, {1, 300}}) {
      lol_mask_estimator* e = SentinelPointer<lol_mask_estimator>();
      FailOnce();
      ExpectOk(lol_mask_estimator_create(&o, h, w, &e));
      EXPECT_STREQ(lol_last_error(), kFailOnceMessage) << "a success leaves the message";
      ASSERT_NE(e, SentinelPointer<lol_mask_estimator>());
      ASSERT_NE(e, nullptr);
      // A fresh estimator: M = 1 everywhere.
      std::vector<float> mask(static_cast<size_t>(h * w), SentinelFloat());
      int32_t r = kSentinelRadius;
      ExpectOk(lol_mask_estimator_finalize(e, mask.data(), &r));
      EXPECT_EQ(mask, std::vector<float>(mask.size(), 1.0f));
      EXPECT_EQ(r, o.reference_radius >= 0 ? o.reference_radius : 0);
      lol_mask_estimator_destroy(e);
    }
  }
  lol_mask_estimator* e = nullptr;
  ExpectOk(lol_mask_estimator_create(nullptr, kMaskH, kMaskW, &e));  // NULL: the defaults
  lol_mask_estimator_destroy(e);
  lol_mask_estimator_destroy(nullptr);
}

// ---- lol_mask_estimator: add, merge, save, finalize ------------------------------------------

// An owned estimator.
struct Estimator {
  explicit Estimator(const lol_mask_options* options = nullptr, int64_t h = kMaskH,
                     int64_t w = kMaskW) {
    EXPECT_EQ(lol_mask_estimator_create(options, h, w, &handle), LOL_OK) << lol_last_error();
  }
  explicit Estimator(lol_mask_estimator* adopted) : handle(adopted) {}
  ~Estimator() { lol_mask_estimator_destroy(handle); }
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  std::vector<uint8_t> Save() const {
    size_t size = 0;
    EXPECT_EQ(lol_mask_estimator_save(handle, nullptr, 0, &size), LOL_OK) << lol_last_error();
    std::vector<uint8_t> bytes(size, kSentinelByte);
    size_t written = 0;
    EXPECT_EQ(lol_mask_estimator_save(handle, bytes.data(), bytes.size(), &written), LOL_OK)
        << lol_last_error();
    EXPECT_EQ(written, size);
    return bytes;
  }
  std::vector<uint32_t> FinalizeBits(int64_t n, int32_t* reference_radius = nullptr) const {
    std::vector<float> mask(static_cast<size_t>(n), SentinelFloat());
    EXPECT_EQ(lol_mask_estimator_finalize(handle, mask.data(), reference_radius), LOL_OK)
        << lol_last_error();
    return BitsOf(mask);
  }

  lol_mask_estimator* handle = nullptr;
};

// B random transitions of (B, C, h, w) in `layout`; the same planes for every layout.
struct Transitions {
  Transitions(uint32_t seed, int64_t b_, int64_t c_, int64_t h_, int64_t w_)
      : b(b_), c(c_), h(h_), w(w_) {
    std::mt19937 rng(seed);
    prev_planes = RandomPlanes(rng, b * c, h * w);
    next_planes = RandomPlanes(rng, b * c, h * w);
    // A sprite in every plane keeps real structure next to the noise: a moved rectangle.
    for (int64_t k = 0; k < b * c && h >= 6 && w >= 7; ++k) {
      for (int64_t i = 0; i < 4; ++i) {
        for (int64_t j = 0; j < 5; ++j) {
          prev_planes[k][static_cast<size_t>(i * w + j)] = 1.0f;
          next_planes[k][static_cast<size_t>((i + 1) * w + j + 1)] = 1.0f;
        }
      }
    }
  }
  int Add(lol_mask_estimator* e, int32_t layout, const lol_options* options = nullptr) const {
    const std::vector<float> p = Pack(prev_planes, b, c, h, w, layout),
                             n = Pack(next_planes, b, c, h, w, layout);
    const lol_shape shape = {b, c, h, w, layout};
    return lol_mask_estimator_add(e, options, &shape, p.data(), n.data());
  }

  int64_t b, c, h, w;
  std::vector<std::vector<float>> prev_planes, next_planes;
};

struct AddArgs {
  explicit AddArgs(int32_t layout) : data(11, 2, 3, kMaskH, kMaskW) {
    lol_options_default(&options);
    shape = {data.b, data.c, data.h, data.w, layout};
    prev = Pack(data.prev_planes, data.b, data.c, data.h, data.w, layout);
    next = Pack(data.next_planes, data.b, data.c, data.h, data.w, layout);
    prev_arg = prev.data();
    next_arg = next.data();
  }
  AddArgs(const AddArgs&) = delete;
  AddArgs& operator=(const AddArgs&) = delete;

  Transitions data;
  lol_options options;
  lol_shape shape;
  std::vector<float> prev, next;
  bool null_estimator = false;
  const lol_options* options_arg = &options;
  const lol_shape* shape_arg = &shape;
  const float* prev_arg;
  const float* next_arg;
};

struct AddCase {
  std::string name;
  std::function<void(AddArgs&)> mutate;
  int status;
  std::vector<std::string> needles;
};

TEST(CEstimatorsMaskAdd, BadArgumentsLeaveTheEstimatorUnchanged) {
  constexpr int kBad = LOL_ERR_INVALID_ARGUMENT;
  const std::vector<AddCase> cases = {
      {"estimator NULL", [](AddArgs& a) { a.null_estimator = true; }, kBad, {"estimator is null"}},
      {"shape NULL", [](AddArgs& a) { a.shape_arg = nullptr; }, kBad, {"shape is null"}},
      {"prev NULL", [](AddArgs& a) { a.prev_arg = nullptr; }, kBad, {"prev is null"}},
      {"next NULL", [](AddArgs& a) { a.next_arg = nullptr; }, kBad, {"next is null"}},
      {"height 10", [](AddArgs& a) { a.shape.height = 10; }, LOL_ERR_SHAPE, {"shape.height = 10"}},
      {"width 12", [](AddArgs& a) { a.shape.width = 12; }, LOL_ERR_SHAPE, {"shape.width = 12"}},
      {"height and width swapped",
       [](AddArgs& a) { std::swap(a.shape.height, a.shape.width); },
       LOL_ERR_SHAPE,
       {"shape.height = 11", "(9, 11)"}},
      {"batch 0", [](AddArgs& a) { a.shape.batch = 0; }, LOL_ERR_SHAPE, {"shape.batch = 0"}},
      {"channels -1",
       [](AddArgs& a) { a.shape.channels = -1; },
       LOL_ERR_SHAPE,
       {"shape.channels = -1"}},
      {"layout 2", [](AddArgs& a) { a.shape.layout = 2; }, kBad, {"layout = 2"}},
      {"options->struct_size 0",
       [](AddArgs& a) { a.options.struct_size = 0; },
       kBad,
       {"options->struct_size = 0"}},
      {"edge_threshold -1",
       [](AddArgs& a) { a.options.edge_threshold = -1.0f; },
       kBad,
       {"options.edge_threshold = -1"}},
      {"prev NaN", [](AddArgs& a) { a.prev[40] = kNaN; }, LOL_ERR_NONFINITE, {"prev[40] = nan"}},
      {"next Inf", [](AddArgs& a) { a.next[0] = kInf; }, LOL_ERR_NONFINITE, {"next[0] = inf"}},
      {"next -Inf, last element",
       [](AddArgs& a) { a.next.back() = -kInf; },
       LOL_ERR_NONFINITE,
       {"next[" + std::to_string(2 * 3 * kMaskH * kMaskW - 1) + "] = -inf"}},
  };
  for (int32_t layout : kLayouts) {
    for (const AddCase& c : cases) {
      SCOPED_TRACE("layout " + std::to_string(layout) + ": " + c.name);
      Estimator e;
      Transitions(5, 2, 3, kMaskH, kMaskW).Add(e.handle, layout);  // not empty
      const std::vector<uint8_t> before = e.Save();
      AddArgs a(layout);
      c.mutate(a);
      const std::vector<uint32_t> prev_bits = BitsOf(a.prev), next_bits = BitsOf(a.next);
      ExpectFailure(lol_mask_estimator_add(a.null_estimator ? nullptr : e.handle, a.options_arg,
                                           a.shape_arg, a.prev_arg, a.next_arg),
                    c.status, c.needles);
      EXPECT_EQ(e.Save(), before) << "a failed add changed the estimator";
      EXPECT_EQ(BitsOf(a.prev), prev_bits);
      EXPECT_EQ(BitsOf(a.next), next_bits);
    }
  }
}

TEST(CEstimatorsMaskAdd, LayoutsOptionsAndUncheckedNonFiniteAgree) {
  const Transitions data(3, 4, 2, kMaskH, kMaskW);
  for (const int32_t given : {-1, 2}) {
    SCOPED_TRACE("reference_radius " + std::to_string(given));
    lol_mask_options mo;
    lol_mask_options_default(&mo);
    mo.reference_radius = given;
    mo.min_count = 1;
    Estimator nchw(&mo), nhwc(&mo), defaults(&mo);
    ExpectOk(data.Add(nchw.handle, LOL_LAYOUT_NCHW));
    ExpectOk(data.Add(nhwc.handle, LOL_LAYOUT_NHWC));
    lol_options o;
    lol_options_default(&o);
    o.num_threads = 1;
    ExpectOk(data.Add(defaults.handle, LOL_LAYOUT_NCHW, &o));
    EXPECT_EQ(nchw.Save(), nhwc.Save());
    EXPECT_EQ(nchw.Save(), defaults.Save());
    int32_t r = kSentinelRadius;
    const std::vector<uint32_t> mask = nchw.FinalizeBits(kMaskH * kMaskW, &r);
    EXPECT_NE(r, kSentinelRadius);
    if (given >= 0) {
      EXPECT_EQ(r, given);
    }
    for (uint32_t bits : mask) {
      float m;
      std::memcpy(&m, &bits, sizeof m);
      EXPECT_GE(m, 0.0f);
      EXPECT_LE(m, 1.0f);
    }

    // check_finite = 0: NaN is accepted and counted as a transition.
    lol_options unchecked;
    lol_options_default(&unchecked);
    unchecked.check_finite = 0;
    std::vector<float> p(static_cast<size_t>(2 * kMaskH * kMaskW), 0.0f), n = p;
    p[7] = kNaN;
    const lol_shape shape = {2, 1, kMaskH, kMaskW, LOL_LAYOUT_NCHW};
    Estimator e(&mo);
    ExpectOk(lol_mask_estimator_add(e.handle, &unchecked, &shape, p.data(), n.data()));
  }
}

TEST(CEstimatorsMaskMerge, ShardsMergeToOnePassAndMismatchesAreRejected) {
  const Transitions first(21, 3, 2, kMaskH, kMaskW), second(22, 2, 2, kMaskH, kMaskW);
  Estimator all, a, b;
  ExpectOk(first.Add(all.handle, LOL_LAYOUT_NCHW));
  ExpectOk(second.Add(all.handle, LOL_LAYOUT_NHWC));
  ExpectOk(first.Add(a.handle, LOL_LAYOUT_NHWC));
  ExpectOk(second.Add(b.handle, LOL_LAYOUT_NCHW));
  const std::vector<uint8_t> b_bytes = b.Save();
  ExpectOk(lol_mask_estimator_merge(a.handle, b.handle));
  EXPECT_EQ(a.Save(), all.Save()) << "merged shards must equal one pass";
  EXPECT_EQ(b.Save(), b_bytes) << "merge changed `from`";
  int32_t ra = -1, rall = -2;
  EXPECT_EQ(a.FinalizeBits(kMaskH * kMaskW, &ra), all.FinalizeBits(kMaskH * kMaskW, &rall));
  EXPECT_EQ(ra, rall);

  constexpr int kBad = LOL_ERR_INVALID_ARGUMENT;
  const std::vector<uint8_t> before = a.Save();
  struct MergeCase {
    std::string name;
    std::function<void(lol_mask_options&)> mutate;
    int64_t h, w;
    int status;
    std::vector<std::string> needles;
  };
  using O = lol_mask_options;
  const auto keep = [](O&) {};
  const std::vector<MergeCase> cases = {
      {"height 10", keep, 10, kMaskW, LOL_ERR_SHAPE, {"(9, 11)", "(10, 11)"}},
      {"width 12", keep, kMaskH, 12, LOL_ERR_SHAPE, {"(9, 11)", "(9, 12)"}},
      {"transposed", keep, kMaskW, kMaskH, LOL_ERR_SHAPE, {"(11, 9)"}},
      {"reference_radius", [](O& o) { o.reference_radius = 3; }, kMaskH, kMaskW, kBad, {}},
      {"reference_quantile", [](O& o) { o.reference_quantile = 0.5f; }, kMaskH, kMaskW, kBad, {}},
      {"rate_lo", [](O& o) { o.rate_lo = 0.01f; }, kMaskH, kMaskW, kBad, {}},
      {"rate_hi", [](O& o) { o.rate_hi = 0.2f; }, kMaskH, kMaskW, kBad, {}},
      {"min_value", [](O& o) { o.min_value = 0.1f; }, kMaskH, kMaskW, kBad, {}},
      {"min_count", [](O& o) { o.min_count = 9; }, kMaskH, kMaskW, kBad, {}},
  };
  for (const MergeCase& c : cases) {
    SCOPED_TRACE(c.name);
    lol_mask_options o;
    lol_mask_options_default(&o);
    c.mutate(o);
    Estimator other(&o, c.h, c.w);
    // Options differ: "different options"; sizes differ: both sizes named.
    const std::vector<std::string> needles =
        c.needles.empty() ? std::vector<std::string>{"different options"} : c.needles;
    ExpectFailure(lol_mask_estimator_merge(a.handle, other.handle), c.status, needles);
    EXPECT_EQ(a.Save(), before) << "a failed merge changed `into`";
  }
  ExpectFailure(lol_mask_estimator_merge(nullptr, b.handle), kBad, {"into is null"},
                "lol_mask_estimator_merge: ");
  ExpectFailure(lol_mask_estimator_merge(a.handle, nullptr), kBad, {"from is null"},
                "lol_mask_estimator_merge: ");
  ExpectFailure(lol_mask_estimator_merge(a.handle, a.handle), kBad, {"itself"});
  EXPECT_EQ(a.Save(), before);
}

TEST(CEstimatorsMaskSave, SizesCapacityAndNothingWrittenOnFailure) {
  Estimator e;
  ExpectOk(Transitions(4, 2, 1, kMaskH, kMaskW).Add(e.handle, LOL_LAYOUT_NCHW));
  size_t needed = kSentinelSize;
  ExpectOk(lol_mask_estimator_save(e.handle, nullptr, 0, &needed));
  ASSERT_NE(needed, kSentinelSize);
  ASSERT_GT(needed, 64u);
  size_t again = kSentinelSize;
  ExpectOk(lol_mask_estimator_save(e.handle, nullptr, 12345, &again));  // capacity ignored
  EXPECT_EQ(again, needed);

  for (size_t capacity : {size_t{0}, size_t{1}, size_t{8}, needed / 2, needed - 1}) {
    SCOPED_TRACE("capacity " + std::to_string(capacity));
    std::vector<uint8_t> buffer(needed + 16, kSentinelByte);
    size_t size = kSentinelSize;
    ExpectFailure(lol_mask_estimator_save(e.handle, buffer.data(), capacity, &size),
                  LOL_ERR_INVALID_ARGUMENT,
                  {"capacity = " + std::to_string(capacity), std::to_string(needed)},
                  "lol_mask_estimator_save: ");
    EXPECT_EQ(size, kSentinelSize) << "*size was written";
    EXPECT_EQ(buffer, std::vector<uint8_t>(needed + 16, kSentinelByte)) << "buffer was written";
  }
  std::vector<uint8_t> buffer(needed + 16, kSentinelByte);
  size_t size = kSentinelSize;
  ExpectFailure(lol_mask_estimator_save(nullptr, buffer.data(), buffer.size(), &size),
                LOL_ERR_INVALID_ARGUMENT, {"estimator is null"}, "lol_mask_estimator_save: ");
  ExpectFailure(lol_mask_estimator_save(e.handle, buffer.data(), buffer.size(), nullptr),
                LOL_ERR_INVALID_ARGUMENT, {"size is null"}, "lol_mask_estimator_save: ");
  ExpectFailure(lol_mask_estimator_save(e.handle, nullptr, 0, nullptr), LOL_ERR_INVALID_ARGUMENT,
                {"size is null"}, "lol_mask_estimator_save: ");
  EXPECT_EQ(size, kSentinelSize);
  EXPECT_EQ(buffer, std::vector<uint8_t>(needed + 16, kSentinelByte));

  // A larger capacity: exactly `needed` bytes written, the rest untouched.
  ExpectOk(lol_mask_estimator_save(e.handle, buffer.data(), buffer.size(), &size));
  EXPECT_EQ(size, needed);
  EXPECT_EQ(std::memcmp(buffer.data(), "LOLMASK\0", 8), 0);
  for (size_t k = needed; k < buffer.size(); ++k)
    EXPECT_EQ(buffer[k], kSentinelByte) << k;
  EXPECT_EQ(
      std::vector<uint8_t>(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(needed)),
      e.Save());
}

TEST(CEstimatorsMaskFinalize, NullArgumentsWriteNothing) {
  Estimator e;
  ExpectOk(Transitions(9, 2, 2, kMaskH, kMaskW).Add(e.handle, LOL_LAYOUT_NCHW));
  std::vector<float> mask(kMaskH * kMaskW, SentinelFloat());
  int32_t r = kSentinelRadius;
  ExpectFailure(lol_mask_estimator_finalize(e.handle, nullptr, &r), LOL_ERR_INVALID_ARGUMENT,
                {"mask is null"}, "lol_mask_estimator_finalize: ");
  ExpectFailure(lol_mask_estimator_finalize(nullptr, mask.data(), &r), LOL_ERR_INVALID_ARGUMENT,
                {"estimator is null"}, "lol_mask_estimator_finalize: ");
  EXPECT_EQ(r, kSentinelRadius);
  EXPECT_EQ(BitsOf(mask), std::vector<uint32_t>(mask.size(), kSentinelBits));
  // reference_radius may be NULL; finalize does not change the estimator.
  const std::vector<uint8_t> before = e.Save();
  ExpectOk(lol_mask_estimator_finalize(e.handle, mask.data(), nullptr));
  EXPECT_EQ(BitsOf(mask), e.FinalizeBits(kMaskH * kMaskW));
  EXPECT_EQ(e.Save(), before);
}

// ---- lol_mask_estimator_load: damaged buffers ------------------------------------------------

using namespace lol_saved;  // the format's fields, checksum and Reseal()

// Loads bytes[0, size) from a vector of exactly that size; returns the status and leaves a
// loaded estimator (if any) destroyed. *out must stay the sentinel on failure.
int LoadExact(const uint8_t* bytes, size_t size, bool* out_untouched) {
  const std::vector<uint8_t> exact(bytes, bytes + size);
  lol_mask_estimator* out = SentinelPointer<lol_mask_estimator>();
  const int status = lol_mask_estimator_load(exact.data(), exact.size(), &out);
  *out_untouched = out == SentinelPointer<lol_mask_estimator>();
  if (status == LOL_OK && !*out_untouched) lol_mask_estimator_destroy(out);
  return status;
}

// A real estimator of (h, w) with some transitions, and its saved bytes.
struct Saved {
  Saved(int32_t reference_radius, int64_t h, int64_t w) : height(h), width(w) {
    lol_mask_options o;
    lol_mask_options_default(&o);
    o.reference_radius = reference_radius;
    o.min_count = 2;
    EXPECT_EQ(lol_mask_estimator_create(&o, h, w, &estimator.handle), LOL_OK) << lol_last_error();
    ExpectOk(Transitions(31, 4, 2, h, w).Add(estimator.handle, LOL_LAYOUT_NCHW));
    ExpectOk(Transitions(32, 4, 2, h, w).Add(estimator.handle, LOL_LAYOUT_NHWC));
    bytes = estimator.Save();
  }
  Estimator estimator{static_cast<lol_mask_estimator*>(nullptr)};
  int64_t height, width;
  std::vector<uint8_t> bytes;
};

// The estimators the damage tests use: the radius given (9 x 11, one count per pixel) and chosen
// from the data (5 x 7: 34 counts per pixel, so a smaller plane keeps the loops fast).
struct SavedCase {
  const char* name;
  int32_t reference_radius;
  int64_t h, w;
};
constexpr SavedCase kSavedCases[] = {{"given r_ref, 9 x 11", 2, kMaskH, kMaskW},
                                     {"chosen r_ref, 5 x 7", -1, 5, 7}};

TEST(CEstimatorsMaskLoad, GoodBufferRoundTripsBitwise) {
  for (const SavedCase& c : kSavedCases) {
    SCOPED_TRACE(c.name);
    const Saved saved(c.reference_radius, c.h, c.w);
    const std::vector<uint8_t> exact = saved.bytes;
    ASSERT_EQ(GetU64(exact, kAtHeight), static_cast<uint64_t>(c.h));
    ASSERT_EQ(GetU64(exact, kAtWidth), static_cast<uint64_t>(c.w));
    ASSERT_EQ(GetU64(exact, kAtTransitions), 8u);
    ASSERT_EQ(GetU64(exact, exact.size() - 8), Fnv1a(exact.data(), exact.size() - 8))
        << "the checksum is FNV-1a 64 of everything before it";
    lol_mask_estimator* out = SentinelPointer<lol_mask_estimator>();
    FailOnce();
    ExpectOk(lol_mask_estimator_load(exact.data(), exact.size(), &out));
    EXPECT_STREQ(lol_last_error(), kFailOnceMessage) << "a success leaves the message";
    ASSERT_NE(out, SentinelPointer<lol_mask_estimator>());
    ASSERT_NE(out, nullptr);
    const Estimator loaded(out);
    EXPECT_EQ(loaded.Save(), exact) << "save(load(buffer)) must be the buffer";
    int32_t r_loaded = -1, r_saved = -2;
    EXPECT_EQ(loaded.FinalizeBits(c.h * c.w, &r_loaded),
              saved.estimator.FinalizeBits(c.h * c.w, &r_saved));
    EXPECT_EQ(r_loaded, r_saved);
    // The loaded estimator keeps counting like the original.
    const Transitions more(33, 2, 2, c.h, c.w);
    ExpectOk(more.Add(loaded.handle, LOL_LAYOUT_NCHW));
    ExpectOk(more.Add(saved.estimator.handle, LOL_LAYOUT_NCHW));
    EXPECT_EQ(loaded.Save(), saved.estimator.Save());
    // A larger buffer holding the same bytes plus garbage is not an estimator.
    std::vector<uint8_t> longer = exact;
    longer.push_back(0);
    bool untouched = false;
    EXPECT_EQ(LoadExact(longer.data(), longer.size(), &untouched), LOL_ERR_INVALID_ARGUMENT);
    EXPECT_TRUE(untouched);
  }
}

TEST(CEstimatorsMaskLoad, EveryTruncationIsRejected) {
  for (const SavedCase& c : kSavedCases) {
    SCOPED_TRACE(c.name);
    const Saved saved(c.reference_radius, c.h, c.w);
    int64_t wrong = 0;
    for (size_t size = 0; size < saved.bytes.size(); ++size) {
      bool untouched = false;
      const int status = LoadExact(saved.bytes.data(), size, &untouched);
      if (status != LOL_ERR_INVALID_ARGUMENT || !untouched) {
        ++wrong;
        ADD_FAILURE() << "size " << size << ": " << lol_status_string(status) << ": "
                      << lol_last_error();
        if (wrong > 10) break;
      }
    }
  }
}

TEST(CEstimatorsMaskLoad, EverySingleByteFlipIsRejected) {
  for (const SavedCase& c : kSavedCases) {
    SCOPED_TRACE(c.name);
    const Saved saved(c.reference_radius, c.h, c.w);
    std::vector<uint8_t> bytes = saved.bytes;
    int64_t wrong = 0;
    for (size_t at = 0; at < bytes.size() && wrong <= 10; ++at) {
      for (uint8_t flip : {uint8_t{0x01}, uint8_t{0x80}}) {
        bytes[at] ^= flip;
        bool untouched = false;
        const int status = LoadExact(bytes.data(), bytes.size(), &untouched);
        bytes[at] ^= flip;
        if (status != LOL_ERR_INVALID_ARGUMENT || !untouched) {
          ++wrong;
          ADD_FAILURE() << "byte " << at << " ^ " << int{flip} << ": " << lol_status_string(status)
                        << ": " << lol_last_error();
        }
      }
    }
    EXPECT_EQ(bytes, saved.bytes);
  }
}

TEST(CEstimatorsMaskLoad, ForeignBuffersAreRejected) {
  const Saved saved(-1, 5, 7);
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<uint8_t> random(saved.bytes.size());
  for (uint8_t& b : random)
    b = static_cast<uint8_t>(byte(rng));
  std::vector<uint8_t> random_with_magic = random;
  std::memcpy(random_with_magic.data(), "LOLMASK\0", 8);
  std::vector<uint8_t> other_magic = saved.bytes;
  std::memcpy(other_magic.data(), "LOLMASQ\0", 8);
  Reseal(other_magic);  // a valid checksum does not make it an estimator
  std::vector<uint8_t> no_nul = saved.bytes;
  no_nul[7] = 'X';
  Reseal(no_nul);
  const std::vector<uint8_t> magic_only(saved.bytes.begin(), saved.bytes.begin() + 8);
  std::vector<uint8_t> magic_and_checksum(saved.bytes.begin(), saved.bytes.begin() + 16);
  Reseal(magic_and_checksum);  // 16 bytes: magic and a correct checksum of the magic
  std::vector<uint8_t> zeros(saved.bytes.size(), 0);

  struct ForeignCase {
    std::string name;
    const std::vector<uint8_t>* bytes;
    std::vector<std::string> needles;
  };
  const std::vector<ForeignCase> cases = {
      {"random bytes", &random, {"magic"}},
      {"random bytes after the magic", &random_with_magic, {"checksum"}},
      {"another magic, valid checksum", &other_magic, {"magic"}},
      {"magic without its NUL, valid checksum", &no_nul, {"magic"}},
      {"zeros", &zeros, {"magic"}},
      {"the magic alone", &magic_only, {}},
      {"magic and a valid checksum of it", &magic_and_checksum, {}},
  };
  for (const ForeignCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::vector<uint8_t> exact = *c.bytes;
    lol_mask_estimator* out = SentinelPointer<lol_mask_estimator>();
    ExpectFailure(lol_mask_estimator_load(exact.data(), exact.size(), &out),
                  LOL_ERR_INVALID_ARGUMENT, c.needles);
    EXPECT_EQ(out, SentinelPointer<lol_mask_estimator>());
  }

  lol_mask_estimator* out = SentinelPointer<lol_mask_estimator>();
  const std::vector<uint8_t> empty;
  ExpectFailure(lol_mask_estimator_load(empty.data(), 0, &out), LOL_ERR_INVALID_ARGUMENT, {});
  const uint8_t one = 'L';
  ExpectFailure(lol_mask_estimator_load(&one, 0, &out), LOL_ERR_INVALID_ARGUMENT, {"magic"});
  ExpectFailure(lol_mask_estimator_load(nullptr, 0, &out), LOL_ERR_INVALID_ARGUMENT,
                {"buffer is null"}, "lol_mask_estimator_load: ");
  ExpectFailure(lol_mask_estimator_load(nullptr, saved.bytes.size(), &out),
                LOL_ERR_INVALID_ARGUMENT, {"buffer is null"}, "lol_mask_estimator_load: ");
  EXPECT_EQ(out, SentinelPointer<lol_mask_estimator>());
  ExpectFailure(lol_mask_estimator_load(saved.bytes.data(), saved.bytes.size(), nullptr),
                LOL_ERR_INVALID_ARGUMENT, {"out is null"}, "lol_mask_estimator_load: ");
}

// A saved estimator rewritten by `edit` and resealed with a valid checksum.
struct RewriteCase {
  std::string name;
  std::function<void(std::vector<uint8_t>&)> edit;
  std::vector<std::string> needles;
};

void ExpectRewritesRejected(const std::vector<uint8_t>& original,
                            const std::vector<RewriteCase>& cases) {
  for (const RewriteCase& c : cases) {
    SCOPED_TRACE(c.name);
    std::vector<uint8_t> bytes = original;
    c.edit(bytes);
    Reseal(bytes);
    const std::vector<uint8_t> exact = bytes;
    lol_mask_estimator* out = SentinelPointer<lol_mask_estimator>();
    const auto start = std::chrono::steady_clock::now();
    const int status = lol_mask_estimator_load(exact.data(), exact.size(), &out);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ExpectFailure(status, LOL_ERR_INVALID_ARGUMENT, c.needles);
    EXPECT_EQ(out, SentinelPointer<lol_mask_estimator>());
    if (status == LOL_OK && out != SentinelPointer<lol_mask_estimator>()) {
      lol_mask_estimator_destroy(out);
    }
    EXPECT_LT(seconds, 0.5) << "a rejected header must not allocate or scan what it claims";
  }
}

// Fields whose values make the buffer something this library does not read, or that contradict
// each other, all behind a valid checksum.
TEST(CEstimatorsMaskLoad, ValidChecksumWithBadContentsIsRejected) {
  const Saved chosen(-1, 5, 7), given(2, kMaskH, kMaskW);
  const size_t chosen_hist = kAtCounts + 8 * 5 * 7 * 34;  // offset of the histogram's size
  const auto u32_at = [](size_t at, uint32_t v) {
    return [=](std::vector<uint8_t>& b) { PutU32(b, at, v); };
  };
  const auto u64_at = [](size_t at, uint64_t v) {
    return [=](std::vector<uint8_t>& b) { PutU64(b, at, v); };
  };
  const auto f32_at = [](size_t at, float v) {
    return [=](std::vector<uint8_t>& b) { PutF32(b, at, v); };
  };
  const std::vector<RewriteCase> common = {
      {"version 2", u32_at(kAtVersion, 2), {"version 2"}},
      {"version 0", u32_at(kAtVersion, 0), {"version 0"}},
      {"version 2^32 - 1", u32_at(kAtVersion, 0xffffffffu), {"version 4294967295"}},
      {"flags 1", u32_at(kAtFlags, 1), {"flags = 1"}},
      // Sizes that fit a plane but not this buffer: rejected before allocating the counts.
      {"height and width 2^15",
       [](std::vector<uint8_t>& b) {
         PutU64(b, kAtHeight, uint64_t{1} << 15);
         PutU64(b, kAtWidth, uint64_t{1} << 15);
       },
       {"truncated"}},
      {"width 2^31 - 1", u64_at(kAtWidth, (uint64_t{1} << 31) - 1), {"truncated"}},
      {"height + 1",
       [](std::vector<uint8_t>& b) { PutU64(b, kAtHeight, GetU64(b, kAtHeight) + 1); },
       {}},
      {"width - 1",
       [](std::vector<uint8_t>& b) { PutU64(b, kAtWidth, GetU64(b, kAtWidth) - 1); },
       {}},
      {"reference_radius -2", u32_at(kAtReferenceRadius, 0xfffffffeu), {"reference_radius = -2"}},
      {"reference_quantile NaN", f32_at(kAtReferenceQuantile, kNaN), {"reference_quantile = nan"}},
      {"reference_quantile 0", f32_at(kAtReferenceQuantile, 0.0f), {"reference_quantile = 0"}},
      {"rate_lo 0.5 > rate_hi", f32_at(kAtRateLo, 0.5f), {"rate_lo = 0.5"}},
      {"rate_hi 2", f32_at(kAtRateHi, 2.0f), {"rate_hi = 2"}},
      {"min_value -1", f32_at(kAtMinValue, -1.0f), {"min_value = -1"}},
      {"min_count 2^64 - 1", u64_at(kAtMinCount, ~uint64_t{0}), {"min_count = -1"}},
      {"transitions negative", u64_at(kAtTransitions, uint64_t{1} << 63), {"negative"}},
      {"a count missing",
       [](std::vector<uint8_t>& b) { b.erase(b.begin() + kAtCounts, b.begin() + kAtCounts + 8); },
       {}},
      {"an extra u64 before the checksum",
       [](std::vector<uint8_t>& b) { b.insert(b.end() - 8, 8, uint8_t{0}); },
       {}},
  };
  ExpectRewritesRejected(chosen.bytes, common);
  ExpectRewritesRejected(given.bytes, common);

  // The radius histogram (reference_radius = -1): its counts must sum to the transition count.
  ASSERT_EQ(GetU64(chosen.bytes, chosen_hist) * 8 + chosen_hist + 16, chosen.bytes.size());
  const uint64_t bins = GetU64(chosen.bytes, chosen_hist);
  ASSERT_GE(bins, 1u);
  const size_t last_bin = chosen_hist + 8 * static_cast<size_t>(bins);
  ExpectRewritesRejected(
      chosen.bytes,
      {
          {"one transition more",
           [](std::vector<uint8_t>& b) {
             PutU64(b, kAtTransitions, GetU64(b, kAtTransitions) + 1);
           },
           {"transition count"}},
          {"one transition fewer",
           [](std::vector<uint8_t>& b) {
             PutU64(b, kAtTransitions, GetU64(b, kAtTransitions) - 1);
           },
           {"transition count"}},
          {"the last bin + 1",
           [=](std::vector<uint8_t>& b) { PutU64(b, last_bin, GetU64(b, last_bin) + 1); },
           {"transition count"}},
          {"the last bin 2^63", u64_at(last_bin, uint64_t{1} << 63), {"radius count"}},
          {"the last bin 2^64 - 1", u64_at(last_bin, ~uint64_t{0}), {"radius count"}},
          {"histogram size + 1",
           [=](std::vector<uint8_t>& b) { PutU64(b, chosen_hist, GetU64(b, chosen_hist) + 1); },
           {"radius histogram"}},
          {"histogram size 2^64 - 1", u64_at(chosen_hist, ~uint64_t{0}), {"radius histogram"}},
          {"histogram emptied",
           [=](std::vector<uint8_t>& b) {
             b.erase(b.begin() + chosen_hist + 8, b.end() - 8);
             PutU64(b, chosen_hist, 0);
           },
           {"transition count"}},
          {"reference_radius -1 -> 3: the counts no longer fit",
           u32_at(kAtReferenceRadius, 3u),
           {}},
      });
}

// ---- Known bugs --------------------------------------------------------------------------------
// Each test below fails until the library bug it names is fixed.

// lol.h: "A truncated, corrupted or foreign buffer gives LOL_ERR_INVALID_ARGUMENT". A header whose
// sizes are zero or too large (behind a valid checksum) gives LOL_ERR_SHAPE instead, with a message
// about a "shape" the caller never passed.
TEST(CEstimatorsKnownBugs, LoadOfAHeaderWithImpossibleSizesIsInvalidArgument) {
  const Saved saved(2, kMaskH, kMaskW);
  const auto sizes = [](uint64_t h, uint64_t w) {
    return [=](std::vector<uint8_t>& b) {
      PutU64(b, kAtHeight, h);
      PutU64(b, kAtWidth, w);
    };
  };
  ExpectRewritesRejected(saved.bytes, {
                                          {"height 2^40", sizes(uint64_t{1} << 40, 11), {}},
                                          {"width 2^40", sizes(9, uint64_t{1} << 40), {}},
                                          {"height 0", sizes(0, 11), {}},
                                          {"width 2^64 - 1", sizes(9, ~uint64_t{0}), {}},
                                          {"2^20 x 2^20", sizes(1u << 20, 1u << 20), {}},
                                      });
}

// lol_c.cpp: "calls the implementation with the C function's name for the messages" (and every
// other C function's message starts with its name). The checks done in lol::RadiusHistogram and
// lol::MaskEstimator name the C++ function instead ("lol::MaskEstimator: shape.height = 0"),
// which a C caller never called (and whose "shape" it never passed).
TEST(CEstimatorsKnownBugs, MessagesStartWithTheCFunctionName) {
  lol_radius_histogram* h = nullptr;
  ASSERT_EQ(lol_radius_histogram_create(&h), LOL_OK);
  const int32_t negative = -1;
  ExpectFailure(lol_radius_histogram_add(h, &negative, 1), LOL_ERR_INVALID_ARGUMENT,
                {"radii[0] = -1"}, "lol_radius_histogram_add: ");
  lol_radius_histogram_destroy(h);

  lol_mask_estimator* out = SentinelPointer<lol_mask_estimator>();
  ExpectFailure(lol_mask_estimator_create(nullptr, 0, kMaskW, &out), LOL_ERR_SHAPE, {"height = 0"},
                "lol_mask_estimator_create: ");
  lol_mask_options o;
  lol_mask_options_default(&o);
  o.min_count = -1;
  ExpectFailure(lol_mask_estimator_create(&o, kMaskH, kMaskW, &out), LOL_ERR_INVALID_ARGUMENT,
                {"min_count = -1"}, "lol_mask_estimator_create: ");

  Estimator e, other(nullptr, kMaskH, kMaskW + 1);
  const std::vector<float> frames(kMaskH * kMaskW, 0.0f);
  const lol_shape wrong = {1, 1, kMaskH + 1, kMaskW, LOL_LAYOUT_NCHW};
  ExpectFailure(lol_mask_estimator_add(e.handle, nullptr, &wrong, frames.data(), frames.data()),
                LOL_ERR_SHAPE, {}, "lol_mask_estimator_add: ");
  const lol_shape right = {1, 1, kMaskH, kMaskW, LOL_LAYOUT_NCHW};
  ExpectFailure(lol_mask_estimator_add(e.handle, nullptr, &right, nullptr, frames.data()),
                LOL_ERR_INVALID_ARGUMENT, {"prev is null"}, "lol_mask_estimator_add: ");
  ExpectFailure(lol_mask_estimator_merge(e.handle, other.handle), LOL_ERR_SHAPE, {},
                "lol_mask_estimator_merge: ");
  const uint8_t junk[16] = {};
  ExpectFailure(lol_mask_estimator_load(junk, sizeof junk, &out), LOL_ERR_INVALID_ARGUMENT,
                {"magic"}, "lol_mask_estimator_load: ");
  EXPECT_EQ(out, SentinelPointer<lol_mask_estimator>());
}

}  // namespace
