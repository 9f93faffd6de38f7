// The C ABI (lol/lol.h) as a C caller sees it. Every entry point given bad input must return the
// documented status, leave a message in lol_last_error() that starts with the function's name and
// names the argument (and its value), and write nothing: every output buffer starts as a sentinel
// NaN bit pattern and every buffer is compared bitwise after the call. Good input to each function
// returns LOL_OK, so that the rejections are meaningful.
#include <lol/lol.h>
#include <lol/version.h>    // LOL_VERSION_MAJOR/MINOR/PATCH (lol.h includes it too)
#include <lol/version.hpp>  // lol::version_string(), the C++ API's

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int32_t kInt32Min = std::numeric_limits<int32_t>::min();
constexpr int32_t kInt32Max = std::numeric_limits<int32_t>::max();
constexpr int64_t kInt64Max = std::numeric_limits<int64_t>::max();
constexpr int64_t kInt64Min = std::numeric_limits<int64_t>::min();
constexpr uint32_t kSentinelBits = 0x7fc0dead;  // a NaN payload no computation here produces

// (B, C, H, W) = (2, 3, 5, 7): small, and no two sizes equal.
constexpr int64_t kBatch = 2, kChannels = 3, kHeight = 5, kWidth = 7;
constexpr int64_t kCount = kBatch * kChannels * kHeight * kWidth;
constexpr int64_t kPlane = kHeight * kWidth;
constexpr int32_t kLayouts[] = {LOL_LAYOUT_NCHW, LOL_LAYOUT_NHWC};

uint32_t BitsOf(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

float Sentinel() {
  float value;
  std::memcpy(&value, &kSentinelBits, sizeof value);
  return value;
}

template <class T>
void AppendBits(const T* data, int64_t count, std::vector<uint32_t>& bits) {
  static_assert(sizeof(T) == sizeof(uint32_t), "32-bit elements only");
  for (int64_t k = 0; k < count; ++k) {
    uint32_t b;
    std::memcpy(&b, data + k, sizeof b);
    bits.push_back(b);
  }
}

// The arguments of one call to any entry point, each a good value until a case breaks one.
// The first tensor input `x` is x (lol_edges, lol_edges_backward), a (lol_dilate*) or pred
// (lol_loss); the second `y` is grad_edges, grad_out or prev; `out` is edges, grad_x, out,
// grad_a or grad_pred. The *_arg pointers are what the call receives. The storage of x and of
// emerge is twice their size, so that an output may be placed across (or right after) their end
// without leaving memory. Points into itself: not copyable.
struct Args {
  explicit Args(int32_t layout) {
    lol_options_default(&options);
    shape = {kBatch, kChannels, kHeight, kWidth, layout};
    x.assign(2 * kCount, 0.0f);
    y.resize(kCount);
    for (int64_t k = 0; k < kCount; ++k) {
      x[k] = std::sin(0.37f * static_cast<float>(k));
      y[k] = std::cos(0.91f * static_cast<float>(k));
    }
    mask.resize(kPlane);
    for (int64_t p = 0; p < kPlane; ++p) {
      mask[p] = static_cast<float>(p % 5) / 4.0f;
    }
    sigma = {0.25f, 0.0f};
    radii = {1, 2};
    out.assign(kCount, Sentinel());
    loss.assign(1, Sentinel());
    emerge.assign(2 * kBatch, Sentinel());  // room for vanish across emerge's end
    vanish.assign(kBatch, Sentinel());
    x_arg = x.data();
    y_arg = y.data();
    mask_arg = mask.data();
    sigma_arg = sigma.data();
    radii_arg = radii.data();
    out_arg = out.data();
    loss_arg = loss.data();
    emerge_arg = emerge.data();
    vanish_arg = vanish.data();
  }
  Args(const Args&) = delete;
  Args& operator=(const Args&) = delete;

  // The bits of every input (x's first kCount elements).
  std::vector<uint32_t> InputBits() const {
    std::vector<uint32_t> bits;
    AppendBits(x.data(), kCount, bits);
    AppendBits(y.data(), kCount, bits);
    AppendBits(mask.data(), kPlane, bits);
    AppendBits(sigma.data(), kBatch, bits);
    AppendBits(radii.data(), kBatch, bits);
    return bits;
  }
  // The bits of every input and of all the output storage.
  std::vector<uint32_t> Bits() const {
    std::vector<uint32_t> bits = InputBits();
    AppendBits(out.data(), kCount, bits);
    AppendBits(loss.data(), 1, bits);
    AppendBits(emerge.data(), 2 * kBatch, bits);
    AppendBits(vanish.data(), kBatch, bits);
    return bits;
  }

  lol_options options;
  lol_shape shape;
  int32_t radius = 1;  // lol_dilate's and lol_dilate_backward's
  std::vector<float> x, y, mask, sigma;
  std::vector<int32_t> radii;  // lol_loss's
  std::vector<float> out, loss, emerge, vanish;

  const lol_options* options_arg = &options;
  const lol_shape* shape_arg = &shape;
  const float* x_arg;
  const float* y_arg;
  const float* mask_arg;
  const float* sigma_arg;
  const int32_t* radii_arg;
  float* out_arg;
  float* loss_arg;
  float* emerge_arg;
  float* vanish_arg;
};

int CallEdges(const Args& a) {
  return lol_edges(a.options_arg, a.shape_arg, a.x_arg, a.out_arg);
}
int CallEdgesBackward(const Args& a) {
  return lol_edges_backward(a.options_arg, a.shape_arg, a.x_arg, a.y_arg, a.out_arg);
}
int CallDilate(const Args& a) {
  return lol_dilate(a.shape_arg, a.x_arg, a.radius, a.out_arg);
}
int CallDilateBackward(const Args& a) {
  return lol_dilate_backward(a.shape_arg, a.x_arg, a.radius, a.y_arg, a.out_arg);
}
int CallLoss(const Args& a) {
  return lol_loss(a.options_arg, a.shape_arg, a.x_arg, a.y_arg, a.mask_arg, a.radii_arg,
                  a.sigma_arg, a.loss_arg, a.emerge_arg, a.vanish_arg, a.out_arg);
}

// An entry point and the names its messages give x, y and out.
struct Api {
  const char* name;
  int (*call)(const Args&);
  const char* x_name;
  const char* y_name;  // nullptr: no second tensor input
  const char* out_name;
  bool is_loss;
};

const Api kEdges = {"lol_edges", CallEdges, "x", nullptr, "edges", false};
const Api kEdgesBackward = {"lol_edges_backward", CallEdgesBackward, "x",
                            "grad_edges",         "grad_x",          false};
const Api kDilate = {"lol_dilate", CallDilate, "a", nullptr, "out", false};
const Api kDilateBackward = {
    "lol_dilate_backward", CallDilateBackward, "a", "grad_out", "grad_a", false};
const Api kLoss = {"lol_loss", CallLoss, "pred", "prev", "grad_pred", true};
const Api kApis[] = {kEdges, kEdgesBackward, kDilate, kDilateBackward, kLoss};
const Api kOptionApis[] = {kEdges, kEdgesBackward, kLoss};  // those that take options

int64_t CountChanged(const std::vector<uint32_t>& before, const std::vector<uint32_t>& after) {
  int64_t changed = 0;
  for (size_t k = 0; k < before.size() && k < after.size(); ++k) {
    changed += before[k] != after[k];
  }
  return changed + static_cast<int64_t>(before.size() != after.size());
}

int64_t CountSentinels(const float* data, int64_t count) {
  int64_t found = 0;
  for (int64_t k = 0; k < count; ++k) {
    found += BitsOf(data[k]) == kSentinelBits;
  }
  return found;
}

// The message FailOnce() leaves in lol_last_error().
constexpr const char* kFailOnceMessage = "lol_dilate: shape is null";

// Leaves a known message in lol_last_error(): a success must leave it as it is (DESIGN.md: the
// message of the thread's last failure).
void FailOnce() {
  ASSERT_EQ(lol_dilate(nullptr, nullptr, 0, nullptr), LOL_ERR_INVALID_ARGUMENT);
  ASSERT_STREQ(lol_last_error(), kFailOnceMessage);
}

// Expects LOL_OK, the last failure's message kept, unchanged inputs and every output that was
// passed written.
void ExpectOk(const Api& api, const Args& args) {
  FailOnce();
  const std::vector<uint32_t> before = args.InputBits();
  const int status = api.call(args);
  EXPECT_EQ(status, LOL_OK) << lol_status_string(status) << ": " << lol_last_error();
  EXPECT_STREQ(lol_last_error(), kFailOnceMessage) << "a success leaves the message";
  EXPECT_EQ(CountChanged(before, args.InputBits()), 0) << "an input was written";
  struct Output {
    const char* name;
    const float* data;
    int64_t count;
  };
  std::vector<Output> outputs = {{api.out_name, args.out_arg, kCount}};
  if (api.is_loss) {
    outputs.push_back({"loss", args.loss_arg, 1});
    outputs.push_back({"emerge", args.emerge_arg, kBatch});
    outputs.push_back({"vanish", args.vanish_arg, kBatch});
  }
  for (const Output& o : outputs) {
    if (o.data != nullptr) {
      EXPECT_EQ(CountSentinels(o.data, o.count), 0) << o.name << " was not written";
    }
  }
}

// Expects `status`, a message "<api>: ..." holding every needle, and no buffer changed.
void ExpectRejected(const Api& api, const Args& args, int status,
                    const std::vector<std::string>& needles) {
  const std::vector<uint32_t> before = args.Bits();
  const int got = api.call(args);
  const std::string message = lol_last_error();
  EXPECT_EQ(got, status) << "got \"" << lol_status_string(got) << "\": " << message;
  EXPECT_EQ(message.rfind(std::string(api.name) + ": ", 0), 0u) << message;
  for (const std::string& needle : needles) {
    EXPECT_NE(message.find(needle), std::string::npos)
        << "\"" << needle << "\" is not in \"" << message << "\"";
  }
  EXPECT_EQ(CountChanged(before, args.Bits()), 0) << "a buffer was written";
  EXPECT_EQ(CountSentinels(args.out.data(), kCount), kCount);
  EXPECT_EQ(CountSentinels(args.loss.data(), 1), 1);
  EXPECT_EQ(CountSentinels(args.emerge.data(), 2 * kBatch), 2 * kBatch);
  EXPECT_EQ(CountSentinels(args.vanish.data(), kBatch), kBatch);
}

// A good baseline broken one way: the expected status (LOL_OK for a call that must succeed) and
// the pieces the message must hold.
struct Case {
  std::string name;
  std::function<void(Args&)> mutate;
  int status;
  std::vector<std::string> needles;
};

// (args.*buffer)[index] = value.
std::function<void(Args&)> SetAt(std::vector<float> Args::*buffer, int64_t index, float value) {
  return [=](Args& a) { (a.*buffer)[static_cast<size_t>(index)] = value; };
}

// `mutate` with options.check_finite = 0.
std::function<void(Args&)> Unchecked(std::function<void(Args&)> mutate) {
  return [=](Args& a) {
    a.options.check_finite = 0;
    mutate(a);
  };
}

void RunCases(const Api& api, const std::vector<Case>& cases) {
  for (int32_t layout : kLayouts) {
    for (const Case& c : cases) {
      SCOPED_TRACE(std::string(api.name) + ", layout " + std::to_string(layout) + ": " + c.name);
      Args args(layout);
      c.mutate(args);
      if (c.status == LOL_OK) {
        ExpectOk(api, args);
      } else {
        ExpectRejected(api, args, c.status, c.needles);
      }
    }
  }
}

// ---- Information functions -------------------------------------------------------------------

TEST(CApiInfo, StatusStringsAreDistinctAndNamed) {
  std::set<std::string> names;
  for (int status = LOL_OK; status <= LOL_ERR_INTERNAL; ++status) {
    const char* name = lol_status_string(status);
    ASSERT_NE(name, nullptr);
    EXPECT_STRNE(name, "");
    EXPECT_STRNE(name, "unknown status") << status;
    names.insert(name);
  }
  EXPECT_EQ(names.size(), 6u);
  EXPECT_STREQ(lol_status_string(LOL_OK), "ok");
  EXPECT_STREQ(lol_status_string(LOL_ERR_INVALID_ARGUMENT), "invalid argument");
  for (int status : {6, -1, 100, kInt32Min, kInt32Max}) {
    EXPECT_STREQ(lol_status_string(status), "unknown status") << status;
  }
  // The pinned values of the header.
  EXPECT_EQ(LOL_ERR_INVALID_ARGUMENT, 1);
  EXPECT_EQ(LOL_ERR_SHAPE, 2);
  EXPECT_EQ(LOL_ERR_NONFINITE, 3);
  EXPECT_EQ(LOL_ERR_OUT_OF_MEMORY, 4);
  EXPECT_EQ(LOL_ERR_INTERNAL, 5);
}

TEST(CApiInfo, VersionStringMatchesTheHeader) {
  const std::string expected = std::to_string(LOL_VERSION_MAJOR) + "." +
                               std::to_string(LOL_VERSION_MINOR) + "." +
                               std::to_string(LOL_VERSION_PATCH);
  ASSERT_NE(lol_version_string(), nullptr);
  EXPECT_EQ(std::string(lol_version_string()), expected);
  EXPECT_EQ(std::string(lol::version_string()), expected);
}

TEST(CApiInfo, SimdTargetIsKnownAndStable) {
  const char* target = lol_simd_target();
  ASSERT_NE(target, nullptr);
  const std::set<std::string> known = {"scalar", "sse2", "avx2", "avx512"};
  EXPECT_EQ(known.count(target), 1u) << target;
  EXPECT_STREQ(lol_simd_target(), target);
}

// ---- lol_options_default ---------------------------------------------------------------------

TEST(CApiOptions, DefaultFillsTheDocumentedValues) {
  lol_options o;
  std::memset(&o, 0xAB, sizeof o);  // every field must be written
  lol_options_default(&o);
  EXPECT_EQ(o.struct_size, sizeof(lol_options));
  EXPECT_EQ(o.value_lo, -1.0f);
  EXPECT_EQ(o.value_hi, 1.0f);
  EXPECT_EQ(o.gradient_operator, LOL_GRADIENT_SOBEL);
  EXPECT_EQ(o.edge_threshold, 0.05f);
  EXPECT_EQ(o.cone_sharpness, 1.0f);
  EXPECT_EQ(o.sigma_gate, 1.0f);
  EXPECT_EQ(o.lambda, 0.01f);
  EXPECT_EQ(o.reduction, LOL_REDUCTION_MEAN);
  EXPECT_EQ(o.num_threads, 0);
  EXPECT_EQ(o.check_finite, 1);
}

TEST(CApiOptions, DefaultOfNullIsHarmless) {
  lol_options_default(nullptr);
  SUCCEED();
}

// ---- Good input ------------------------------------------------------------------------------

TEST(CApiGood, EveryFunctionSucceeds) {
  for (const Api& api : kApis) {
    for (int32_t layout : kLayouts) {
      SCOPED_TRACE(std::string(api.name) + ", layout " + std::to_string(layout));
      Args args(layout);
      ExpectOk(api, args);
    }
  }
}

TEST(CApiGood, EachOptionValueAtItsLimitSucceeds) {
  const std::vector<Case> cases = {
      {"options NULL: the defaults", [](Args& a) { a.options_arg = nullptr; }, LOL_OK, {}},
      {"central, sum, one thread, unchecked",
       [](Args& a) {
         a.options.gradient_operator = LOL_GRADIENT_CENTRAL;
         a.options.reduction = LOL_REDUCTION_SUM;
         a.options.num_threads = 1;
         a.options.check_finite = 0;
       },
       LOL_OK,
       {}},
      {"edge_threshold 0, cone_sharpness tiny, lambda 0",
       [](Args& a) {
         a.options.edge_threshold = 0.0f;
         a.options.cone_sharpness = 1e-6f;
         a.options.lambda = 0.0f;
       },
       LOL_OK,
       {}},
      {"num_threads above the plane count",
       [](Args& a) { a.options.num_threads = 1000; },
       LOL_OK,
       {}},
  };
  for (const Api& api : kOptionApis) {
    RunCases(api, cases);
  }
}

TEST(CApiGood, NullOptionsMeanTheDefaults) {
  for (const Api& api : kOptionApis) {
    for (int32_t layout : kLayouts) {
      SCOPED_TRACE(std::string(api.name) + ", layout " + std::to_string(layout));
      Args defaults(layout), null(layout);
      null.options_arg = nullptr;
      ASSERT_EQ(api.call(defaults), LOL_OK) << lol_last_error();
      ASSERT_EQ(api.call(null), LOL_OK) << lol_last_error();
      EXPECT_EQ(CountChanged(defaults.Bits(), null.Bits()), 0);
    }
  }
}

TEST(CApiGood, OptionalLossPointersMayBeNull) {
  RunCases(kLoss, {
                      {"mask NULL", [](Args& a) { a.mask_arg = nullptr; }, LOL_OK, {}},
                      {"sigma NULL", [](Args& a) { a.sigma_arg = nullptr; }, LOL_OK, {}},
                      {"emerge and vanish NULL",
                       [](Args& a) { a.emerge_arg = a.vanish_arg = nullptr; },
                       LOL_OK,
                       {}},
                      {"grad_pred NULL", [](Args& a) { a.out_arg = nullptr; }, LOL_OK, {}},
                      {"every optional pointer NULL",
                       [](Args& a) {
                         a.options_arg = nullptr;
                         a.mask_arg = a.sigma_arg = nullptr;
                         a.emerge_arg = a.vanish_arg = a.out_arg = nullptr;
                       },
                       LOL_OK,
                       {}},
                      {"sigma -0 and +inf, unchecked (w = 1 and 0)",
                       [](Args& a) {
                         a.options.check_finite = 0;
                         a.sigma = {-0.0f, kInf};
                       },
                       LOL_OK,
                       {}},
                      {"mask exactly 0 and 1",
                       [](Args& a) {
                         a.mask[0] = 0.0f;
                         a.mask[1] = 1.0f;
                       },
                       LOL_OK,
                       {}},
                  });
}

TEST(CApiGood, RadiusZeroAndHugeAreAccepted) {
  const std::vector<Case> cases = {
      {"radius 0",
       [](Args& a) {
         a.radius = 0;
         a.radii = {0, 0};
       },
       LOL_OK,
       {}},
      {"radius INT32_MAX",
       [](Args& a) {
         a.radius = kInt32Max;
         a.radii = {kInt32Max, 3};
       },
       LOL_OK,
       {}},
  };
  for (const Api& api : {kDilate, kDilateBackward, kLoss}) {
    RunCases(api, cases);
  }
}

TEST(CApiGood, OutputRightAfterAnInputIsNotAnOverlap) {
  for (const Api& api : kApis) {
    RunCases(api, {{"out starts where x ends",
                    [](Args& a) { a.out_arg = a.x.data() + kCount; },
                    LOL_OK,
                    {}}});
  }
}

// ---- Shapes ----------------------------------------------------------------------------------

// Sizes (batch, channels, height, width) that must give LOL_ERR_SHAPE and a message holding
// `needle`, in any layout.
Case BadSizes(int64_t batch, int64_t channels, int64_t height, int64_t width,
              const std::string& needle) {
  const std::string name = "sizes (" + std::to_string(batch) + ", " + std::to_string(channels) +
                           ", " + std::to_string(height) + ", " + std::to_string(width) + ")";
  return {name,
          [=](Args& a) {
            a.shape = {batch, channels, height, width, a.shape.layout};
          },
          LOL_ERR_SHAPE,
          {needle}};
}

std::vector<Case> ShapeCases() {
  constexpr int64_t k20 = int64_t{1} << 20, k31 = int64_t{1} << 31, k32 = int64_t{1} << 32;
  constexpr int64_t k61 = int64_t{1} << 61, k62 = int64_t{1} << 62;
  const std::string all20 = std::to_string(k20);
  return {
      {"shape NULL",
       [](Args& a) { a.shape_arg = nullptr; },
       LOL_ERR_INVALID_ARGUMENT,
       {"shape is null"}},
      BadSizes(0, 3, 5, 7, "shape.batch = 0"),
      BadSizes(-1, 3, 5, 7, "shape.batch = -1"),
      BadSizes(kInt64Min, 3, 5, 7, "shape.batch = " + std::to_string(kInt64Min)),
      BadSizes(2, 0, 5, 7, "shape.channels = 0"),
      BadSizes(2, -3, 5, 7, "shape.channels = -3"),
      BadSizes(2, 3, 0, 7, "shape.height = 0"),
      BadSizes(2, 3, -1, 7, "shape.height = -1"),
      BadSizes(2, 3, 5, 0, "shape.width = 0"),
      BadSizes(2, 3, 5, -7, "shape.width = -7"),
      BadSizes(2, 3, 0, -7, "shape.height = 0"),  // the first bad size is named
      // The element count overflows int64.
      BadSizes(k20, k20, k20, k20, "(" + all20 + ", " + all20 + ", " + all20 + ", " + all20 + ")"),
      BadSizes(k32, k32, 1, 1, "(" + std::to_string(k32) + ", " + std::to_string(k32) + ", 1, 1)"),
      BadSizes(kInt64Max, 1, 1, 1, std::to_string(kInt64Max)),
      BadSizes(kInt64Max, 3, 5, 7, std::to_string(kInt64Max)),
      // The byte size (4 * count) overflows int64.
      BadSizes(k62, 1, 1, 1, "(" + std::to_string(k62) + ", 1, 1, 1)"),
      BadSizes(1, k61, 1, 1, "(1, " + std::to_string(k61) + ", 1, 1)"),
      // A side of 2^31 or more.
      BadSizes(1, 1, k31, 1, "shape.height = 2147483648"),
      BadSizes(1, 1, 1, k31, "shape.width = 2147483648"),
      BadSizes(2, 3, 5, int64_t{1} << 40, "shape.width = " + std::to_string(int64_t{1} << 40)),
      {"layout 2", [](Args& a) { a.shape.layout = 2; }, LOL_ERR_INVALID_ARGUMENT, {"layout = 2"}},
      {"layout -1",
       [](Args& a) { a.shape.layout = -1; },
       LOL_ERR_INVALID_ARGUMENT,
       {"layout = -1"}},
  };
}

TEST(CApiShape, BadShapesAreRejectedBeforeAnyAccess) {
  for (const Api& api : kApis) {
    RunCases(api, ShapeCases());
  }
}

// ---- Null pointers ---------------------------------------------------------------------------

TEST(CApiNull, RequiredPointersMustNotBeNull) {
  for (const Api& api : kApis) {
    std::vector<Case> cases = {
        {"x NULL",
         [](Args& a) { a.x_arg = nullptr; },
         LOL_ERR_INVALID_ARGUMENT,
         {std::string(api.x_name) + " is null"}},
        {"out NULL",
         [](Args& a) { a.out_arg = nullptr; },
         LOL_ERR_INVALID_ARGUMENT,
         {std::string(api.out_name) + " is null"}},
        {"everything NULL",
         [](Args& a) {
           a.options_arg = nullptr;
           a.shape_arg = nullptr;
           a.x_arg = a.y_arg = a.mask_arg = a.sigma_arg = nullptr;
           a.radii_arg = nullptr;
           a.out_arg = a.loss_arg = a.emerge_arg = a.vanish_arg = nullptr;
         },
         LOL_ERR_INVALID_ARGUMENT,
         {"is null"}},
    };
    if (api.y_name) {
      cases.push_back({"y NULL",
                       [](Args& a) { a.y_arg = nullptr; },
                       LOL_ERR_INVALID_ARGUMENT,
                       {std::string(api.y_name) + " is null"}});
    }
    if (api.is_loss) {
      // grad_pred may be NULL: replace the out case.
      cases[1] = {"loss NULL",
                  [](Args& a) { a.loss_arg = nullptr; },
                  LOL_ERR_INVALID_ARGUMENT,
                  {"loss is null"}};
      cases.push_back({"radius NULL",
                       [](Args& a) { a.radii_arg = nullptr; },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"radius is null"}});
      cases.push_back({"loss NULL with nothing else to write",
                       [](Args& a) {
                         a.loss_arg = nullptr;
                         a.emerge_arg = a.vanish_arg = a.out_arg = nullptr;
                       },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"loss is null"}});
    }
    RunCases(api, cases);
  }
}

// ---- Options ---------------------------------------------------------------------------------

// Sets one option to `value`: LOL_ERR_INVALID_ARGUMENT with a message holding "<shown>,"
// ("options.lambda = nan" for options.lambda = NaN).
template <class T, class U>
Case BadOption(T lol_options::*field, U value, const std::string& shown) {
  return {shown,
          [=](Args& a) { a.options.*field = static_cast<T>(value); },
          LOL_ERR_INVALID_ARGUMENT,
          {shown + ","}};
}

std::vector<Case> OptionCases() {
  const uint32_t size = sizeof(lol_options);
  const std::string size_text = std::to_string(size);
  return {
      BadOption(&lol_options::struct_size, 0, "options->struct_size = 0"),
      BadOption(&lol_options::struct_size, size - 1,
                "options->struct_size = " + std::to_string(size - 1)),
      BadOption(&lol_options::struct_size, size + 4,
                "options->struct_size = " + std::to_string(size + 4)),
      {"struct_size names the expected size",
       [](Args& a) { a.options.struct_size = 0; },
       LOL_ERR_INVALID_ARGUMENT,
       {"must be sizeof(lol_options) = " + size_text}},
      {"value_lo == value_hi",
       [](Args& a) { a.options.value_lo = a.options.value_hi = 0.5f; },
       LOL_ERR_INVALID_ARGUMENT,
       {"options.value_lo = 0.5", "options.value_hi = 0.5"}},
      {"value_lo > value_hi",
       [](Args& a) {
         a.options.value_lo = 1.0f;
         a.options.value_hi = -1.0f;
       },
       LOL_ERR_INVALID_ARGUMENT,
       {"options.value_lo = 1", "options.value_hi = -1"}},
      BadOption(&lol_options::value_lo, kNaN, "options.value_lo = nan"),
      BadOption(&lol_options::value_lo, -kInf, "options.value_lo = -inf"),
      BadOption(&lol_options::value_hi, kInf, "options.value_hi = inf"),
      BadOption(&lol_options::value_hi, kNaN, "options.value_hi = nan"),
      {"value range overflows float",
       [](Args& a) {
         a.options.value_lo = -3e38f;
         a.options.value_hi = 3e38f;
       },
       LOL_ERR_INVALID_ARGUMENT,
       {"options.value_hi - options.value_lo"}},
      {"value range too wide for E's squares",
       [](Args& a) {
         a.options.value_lo = 0.0f;
         a.options.value_hi = 2e16f;
       },
       LOL_ERR_INVALID_ARGUMENT,
       {"options.value_hi - options.value_lo = 2.00000005e+16", "must be in [1e-16, 1e16]"}},
      {"value range too narrow for E's squares",
       [](Args& a) {
         a.options.value_lo = 0.0f;
         a.options.value_hi = 1e-17f;
       },
       LOL_ERR_INVALID_ARGUMENT,
       {"options.value_hi - options.value_lo = 9.99999984e-18", "must be in [1e-16, 1e16]"}},
      BadOption(&lol_options::gradient_operator, 2, "options->gradient_operator = 2"),
      BadOption(&lol_options::gradient_operator, -1, "options->gradient_operator = -1"),
      BadOption(&lol_options::edge_threshold, -0.1f, "options.edge_threshold = -0.100000001"),
      BadOption(&lol_options::edge_threshold, 1.0f, "options.edge_threshold = 1"),
      BadOption(&lol_options::edge_threshold, kNaN, "options.edge_threshold = nan"),
      BadOption(&lol_options::cone_sharpness, 0.0f, "options.cone_sharpness = 0"),
      BadOption(&lol_options::cone_sharpness, -1.0f, "options.cone_sharpness = -1"),
      BadOption(&lol_options::cone_sharpness, 1.5f, "options.cone_sharpness = 1.5"),
      BadOption(&lol_options::cone_sharpness, kNaN, "options.cone_sharpness = nan"),
      BadOption(&lol_options::sigma_gate, 0.0f, "options.sigma_gate = 0"),
      BadOption(&lol_options::sigma_gate, -2.0f, "options.sigma_gate = -2"),
      BadOption(&lol_options::sigma_gate, kNaN, "options.sigma_gate = nan"),
      BadOption(&lol_options::sigma_gate, kInf, "options.sigma_gate = inf"),
      BadOption(&lol_options::lambda, -0.5f, "options.lambda = -0.5"),
      BadOption(&lol_options::lambda, kNaN, "options.lambda = nan"),
      BadOption(&lol_options::lambda, kInf, "options.lambda = inf"),
      BadOption(&lol_options::reduction, 2, "options->reduction = 2"),
      BadOption(&lol_options::reduction, -1, "options->reduction = -1"),
      BadOption(&lol_options::check_finite, 2, "options->check_finite = 2"),
      BadOption(&lol_options::check_finite, -1, "options->check_finite = -1"),
      BadOption(&lol_options::num_threads, -1, "options.num_threads = -1"),
  };
}

TEST(CApiOptions, BadOptionsAreRejected) {
  for (const Api& api : kOptionApis) {
    RunCases(api, OptionCases());
  }
}

// An integer option's value is shown as the integer it is, not rounded to 9 digits.
TEST(CApiOptions, IntegerOptionValuesAreShownExactly) {
  for (const Api& api : kOptionApis) {
    RunCases(api, {BadOption(&lol_options::num_threads, kInt32Min,
                             "options.num_threads = " + std::to_string(kInt32Min)),
                   BadOption(&lol_options::num_threads, -1234567891,
                             "options.num_threads = -1234567891")});
  }
}

// ---- Radius ----------------------------------------------------------------------------------

TEST(CApiRadius, NegativeRadiusIsRejected) {
  const std::vector<Case> dilate_cases = {
      {"radius -1", [](Args& a) { a.radius = -1; }, LOL_ERR_INVALID_ARGUMENT, {"radius = -1"}},
      {"radius INT32_MIN",
       [](Args& a) { a.radius = kInt32Min; },
       LOL_ERR_INVALID_ARGUMENT,
       {"radius = " + std::to_string(kInt32Min)}},
  };
  RunCases(kDilate, dilate_cases);
  RunCases(kDilateBackward, dilate_cases);
  RunCases(kLoss, {
                      {"radius[1] -1",
                       [](Args& a) { a.radii[1] = -1; },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"radius[1] = -1"}},
                      {"radius[0] INT32_MIN",
                       [](Args& a) { a.radii[0] = kInt32Min; },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"radius[0] = " + std::to_string(kInt32Min)}},
                  });
}

// ---- Non-finite inputs -----------------------------------------------------------------------

std::string Show(float value) {
  if (std::isnan(value)) return "nan";
  return value > 0 ? "inf" : "-inf";
}

TEST(CApiFinite, NonFiniteInputsAreRejectedWhenChecked) {
  constexpr int64_t kAt = 17;  // a tensor element; mask[4]; sigma[1]
  for (const Api& api : kOptionApis) {
    std::vector<Case> cases;
    for (float bad : {kNaN, kInf, -kInf}) {
      const std::string v = Show(bad);
      cases.push_back({"x " + v,
                       SetAt(&Args::x, kAt, bad),
                       LOL_ERR_NONFINITE,
                       {std::string(api.x_name) + "[17] = " + v}});
      if (api.y_name) {
        cases.push_back({"y " + v,
                         SetAt(&Args::y, kAt, bad),
                         LOL_ERR_NONFINITE,
                         {std::string(api.y_name) + "[17] = " + v}});
      }
      if (api.is_loss) {
        cases.push_back(
            {"mask " + v, SetAt(&Args::mask, 4, bad), LOL_ERR_NONFINITE, {"mask[4] = " + v}});
        cases.push_back(
            {"sigma " + v, SetAt(&Args::sigma, 1, bad), LOL_ERR_NONFINITE, {"sigma[1] = " + v}});
      }
    }
    cases.push_back({"the first of two NaNs is named",
                     [](Args& a) { a.x[kCount - 1] = a.x[3] = kNaN; },
                     LOL_ERR_NONFINITE,
                     {std::string(api.x_name) + "[3] = nan"}});
    RunCases(api, cases);
  }
}

TEST(CApiFinite, UncheckedNonFiniteTensorsAreAccepted) {
  // check_finite = 0: the values are unspecified, but the call succeeds and writes every output.
  for (const Api& api : kOptionApis) {
    RunCases(api, {
                      {"x NaN", Unchecked(SetAt(&Args::x, 17, kNaN)), LOL_OK, {}},
                      {"x +Inf", Unchecked(SetAt(&Args::x, 17, kInf)), LOL_OK, {}},
                      {"y -Inf", Unchecked(SetAt(&Args::y, 3, -kInf)), LOL_OK, {}},
                      {"x all NaN",
                       Unchecked([](Args& a) { std::fill(a.x.begin(), a.x.end(), kNaN); }),
                       LOL_OK,
                       {}},
                  });
  }
  // lol_dilate and lol_dilate_backward never check their inputs.
  for (const Api& api : {kDilate, kDilateBackward}) {
    RunCases(api, {{"a NaN", SetAt(&Args::x, 17, kNaN), LOL_OK, {}},
                   {"grad_out Inf", SetAt(&Args::y, 17, kInf), LOL_OK, {}}});
  }
}

// The frames E is taken of must lie within +-2^124: E's Sobel sums reach 8 times a value, and
// beyond 2^127 they overflow, inf - inf is NaN and so was the gradient. The first float beyond
// is refused (check_finite on) and names its element; 2^124 itself passes. grad_edges is not a
// frame: a large upstream gradient is the caller's.
TEST(CApiFinite, FramesBeyondTwoToThe124AreRejectedWhenChecked) {
  const float limit = 0x1p124f, beyond = std::nextafter(limit, kInf);
  const float largest = std::numeric_limits<float>::max();
  auto two_bad = [](float first, float second) {  // x[3] and x[9]
    return [=](Args& a) {
      a.x[3] = first;
      a.x[9] = second;
    };
  };
  for (const Api& api : kOptionApis) {
    const std::string x = api.x_name;
    std::vector<Case> cases = {
        {"x 2^124", SetAt(&Args::x, 17, limit), LOL_OK, {}},
        {"x -2^124", SetAt(&Args::x, 17, -limit), LOL_OK, {}},
        {"x beyond 2^124",
         SetAt(&Args::x, 17, beyond),
         LOL_ERR_INVALID_ARGUMENT,
         {x + "[17] = 2.12676505e+37", "2^124"}},
        {"x -FLT_MAX",
         SetAt(&Args::x, 5, -largest),
         LOL_ERR_INVALID_ARGUMENT,
         {x + "[5] = -3.40282347e+38"}},
        {"the first bad element is named, NaN after",
         two_bad(largest, kNaN),
         LOL_ERR_INVALID_ARGUMENT,
         {x + "[3] = 3.40282347e+38"}},
        {"the first bad element is named, NaN before",
         two_bad(kNaN, largest),
         LOL_ERR_NONFINITE,
         {x + "[3] = nan"}},
        {"unchecked", Unchecked(SetAt(&Args::x, 17, largest)), LOL_OK, {}},
    };
    if (api.is_loss) {
      cases.push_back({"y beyond 2^124",
                       SetAt(&Args::y, 0, -beyond),
                       LOL_ERR_INVALID_ARGUMENT,
                       {std::string(api.y_name) + "[0] = -2.12676505e+37"}});
    } else if (api.y_name) {
      cases.push_back({"grad_edges FLT_MAX", SetAt(&Args::y, 17, largest), LOL_OK, {}});
    }
    RunCases(api, cases);
  }
}

// ---- Mask and sigma values -------------------------------------------------------------------

TEST(CApiLoss, MaskAndSigmaOutOfRangeAreRejected) {
  constexpr int kBad = LOL_ERR_INVALID_ARGUMENT;
  RunCases(
      kLoss,
      {
          {"mask -0.1", SetAt(&Args::mask, 4, -0.1f), kBad, {"mask[4] = -0.1"}},
          {"mask 1.5", SetAt(&Args::mask, 4, 1.5f), kBad, {"mask[4] = 1.5"}},
          {"mask NaN, unchecked", Unchecked(SetAt(&Args::mask, 4, kNaN)), kBad, {"mask[4] = nan"}},
          {"mask +Inf, unchecked", Unchecked(SetAt(&Args::mask, 4, kInf)), kBad, {"mask[4] = inf"}},
          {"sigma -0.5", SetAt(&Args::sigma, 1, -0.5f), kBad, {"sigma[1] = -0.5"}},
          {"sigma NaN, unchecked",
           Unchecked(SetAt(&Args::sigma, 1, kNaN)),
           kBad,
           {"sigma[1] = nan"}},
          {"sigma -Inf, unchecked",
           Unchecked(SetAt(&Args::sigma, 0, -kInf)),
           kBad,
           {"sigma[0] = -inf"}},
      });
}

// ---- Overlapping buffers ---------------------------------------------------------------------

TEST(CApiOverlap, OutputsMustNotOverlapInputsOrEachOther) {
  for (const Api& api : kApis) {
    const std::string out = api.out_name;
    std::vector<Case> cases = {
        {"out == x",
         [](Args& a) { a.out_arg = a.x.data(); },
         LOL_ERR_INVALID_ARGUMENT,
         {out + " overlaps the input " + api.x_name}},
        {"out starts inside x",
         [](Args& a) { a.out_arg = a.x.data() + kCount - 1; },
         LOL_ERR_INVALID_ARGUMENT,
         {out + " overlaps the input " + api.x_name}},
    };
    if (api.y_name) {
      cases.push_back({"out == y",
                       [](Args& a) { a.out_arg = a.y.data(); },
                       LOL_ERR_INVALID_ARGUMENT,
                       {out + " overlaps the input " + api.y_name}});
    }
    if (api.is_loss) {
      cases.push_back({"grad_pred over mask",
                       [](Args& a) { a.out_arg = a.mask.data(); },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"grad_pred overlaps the input mask"}});
      cases.push_back({"emerge == vanish",
                       [](Args& a) { a.vanish_arg = a.emerge.data(); },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"vanish overlaps the output emerge"}});
      cases.push_back({"vanish starts at emerge's last entry",
                       [](Args& a) { a.vanish_arg = a.emerge.data() + kBatch - 1; },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"overlaps the output"}});
      cases.push_back({"loss == emerge",
                       [](Args& a) { a.loss_arg = a.emerge.data(); },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"emerge overlaps the output loss"}});
      cases.push_back({"loss == pred",
                       [](Args& a) { a.loss_arg = a.x.data(); },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"loss overlaps the input pred"}});
      cases.push_back({"loss inside grad_pred",
                       [](Args& a) { a.loss_arg = a.out.data() + 5; },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"grad_pred overlaps the output loss"}});
      cases.push_back({"emerge == sigma",
                       [](Args& a) { a.emerge_arg = a.sigma.data(); },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"emerge overlaps the input sigma"}});
      cases.push_back({"vanish == radius",
                       [](Args& a) { a.vanish_arg = reinterpret_cast<float*>(a.radii.data()); },
                       LOL_ERR_INVALID_ARGUMENT,
                       {"vanish overlaps the input radius"}});
    }
    RunCases(api, cases);
  }
}

// ---- lol_last_error --------------------------------------------------------------------------

TEST(CApiLastError, MessageIsThreadLocal) {
  ASSERT_EQ(lol_dilate(nullptr, nullptr, 0, nullptr), LOL_ERR_INVALID_ARGUMENT);
  const std::string mine = lol_last_error();
  EXPECT_EQ(mine, "lol_dilate: shape is null");

  std::string initial, theirs, after_success;
  int status = -1, ok_status = -1;
  std::thread other([&] {
    initial = lol_last_error();
    lol_shape bad = {kBatch, kChannels, 0, kWidth, LOL_LAYOUT_NCHW};
    float a = 0.0f, out = 0.0f;
    status = lol_dilate(&bad, &a, 0, &out);
    theirs = lol_last_error();
    lol_shape one = {1, 1, 1, 1, LOL_LAYOUT_NCHW};
    ok_status = lol_dilate(&one, &a, 0, &out);
    after_success = lol_last_error();
  });
  other.join();

  EXPECT_EQ(initial, "") << "a new thread starts with no message";
  EXPECT_EQ(status, LOL_ERR_SHAPE);
  EXPECT_EQ(theirs.rfind("lol_dilate: shape.height = 0", 0), 0u) << theirs;
  EXPECT_EQ(ok_status, LOL_OK);
  EXPECT_EQ(after_success, theirs) << "a success leaves the last failure's message";
  EXPECT_EQ(std::string(lol_last_error()), mine) << "another thread changed this one's message";
}

}  // namespace
