// What the libFuzzer harnesses share: a decoder that turns any bytes into the arguments of a C
// ABI call (small sizes, options that are mostly sane and sometimes hostile, tensors), a model
// of which shapes the library must accept, and checks that abort, so that libFuzzer reports
// them like a sanitizer's. Every harness treats a non-OK status as a fine outcome, but
// LOL_ERR_INTERNAL, a failure with a wrong message, or a written output is a finding.
#pragma once

#include <lol/lol.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace lol_fuzz {

[[noreturn]] inline void finding(const char* what, const std::string& detail = "") {
  std::fprintf(stderr, "lol fuzz finding: %s %s\n(last error: %s)\n", what, detail.c_str(),
               lol_last_error());
  std::abort();
}

inline void require(bool ok, const char* what, const std::string& detail = "") {
  if (!ok) finding(what, detail);
}

// The bytes, read front to back; past the end every value is 0.
class Input {
 public:
  Input(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  uint32_t u32() {
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k)
      v |= static_cast<uint32_t>(byte()) << (8 * k);
    return v;
  }
  uint64_t u64() { return u32() | static_cast<uint64_t>(u32()) << 32; }
  int32_t i32() { return static_cast<int32_t>(u32()); }
  int64_t i64() { return static_cast<int64_t>(u64()); }
  float bits() {
    const uint32_t b = u32();
    float f;
    std::memcpy(&f, &b, sizeof f);
    return f;
  }
  bool flag() { return (byte() & 1) != 0; }
  // In [lo, hi]; for small ranges only.
  int64_t range(int64_t lo, int64_t hi) {
    return lo + static_cast<int64_t>(byte()) % (hi - lo + 1);
  }

  // A float option: mostly in [lo, hi], sometimes a special value, sometimes any 32 bits.
  float number(float lo, float hi) {
    static const float special[] = {0.0f,       -0.0f,    1.0f,      -1.0f,   0.5f,
                                    NAN,        INFINITY, -INFINITY, FLT_MIN, FLT_MAX,
                                    -FLT_MAX,   1e-45f,   1e-30f,    1e30f,   0x1.fffffep-1f,
                                    1.0000001f, 0.05f,    0.01f,     -1e-45f, 2.0f};
    const uint8_t how = byte();
    if (how < 200) return lo + (hi - lo) * (static_cast<float>(byte()) / 255.0f);
    if (how < 240) return special[how % (sizeof special / sizeof special[0])];
    return bits();
  }

  // An int32 option: mostly in [lo, hi], sometimes a hostile value.
  int32_t integer(int32_t lo, int32_t hi) {
    static const int32_t special[] = {0, -1, -2, 1, 2, INT32_MAX, INT32_MIN, 1 << 30, 33, 32};
    const uint8_t how = byte();
    if (how < 220) return static_cast<int32_t>(range(lo, hi));
    if (how < 248) return special[how % (sizeof special / sizeof special[0])];
    return i32();
  }

  // A size: mostly 1 .. max, sometimes one no buffer can have (or not a size at all).
  int64_t size(int64_t max) {
    static const int64_t special[] = {0,
                                      -1,
                                      INT64_MIN,
                                      INT64_MAX,
                                      int64_t{1} << 31,
                                      (int64_t{1} << 31) - 1,
                                      int64_t{1} << 27,
                                      int64_t{1} << 28,
                                      int64_t{1} << 55,
                                      int64_t{1} << 62};
    const uint8_t how = byte();
    if (how < 244) return 1 + static_cast<int64_t>(byte()) % max;
    if (how < 254) return special[how % (sizeof special / sizeof special[0])];
    return i64();
  }

  size_t remaining() const { return size_ - at_; }
  const uint8_t* rest() const { return data_ + at_; }
  void skip(size_t n) { at_ = n < remaining() ? at_ + n : size_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t at_ = 0;
};

// Elements a harness allocates for a tensor at most; larger valid shapes are not called.
constexpr int64_t kMaxElements = 6 * 1024;
// What a harness passes for a shape the library must refuse (it must not read past it).
constexpr int64_t kSmall = 64;

// The library's contract for sizes (lol.h, check.cpp): each > 0, height and width < 2^31, and at
// most 2^56 bytes. Returns the element count, or -1 for a shape that must be refused.
inline int64_t valid_count(int64_t b, int64_t c, int64_t h, int64_t w) {
  if (b <= 0 || c <= 0 || h <= 0 || w <= 0) return -1;
  if (h > INT32_MAX || w > INT32_MAX) return -1;
  int64_t count = 1;
  for (int64_t s : {b, c, h, w}) {
    if (__builtin_mul_overflow(count, s, &count)) return -1;
  }
  if (count > (int64_t{1} << 54)) return -1;
  return count;
}

// A (B, C, H, W) shape; `count` is its element count, -1 when the library must refuse it.
struct Shape {
  lol_shape shape;
  int64_t count;
  bool hostile_layout;
  // How many elements to allocate: count, or kSmall for a shape that is refused.
  int64_t storage() const { return count < 0 || hostile_layout ? kSmall : count; }
  bool callable() const { return count <= kMaxElements; }
  bool must_fail() const { return count < 0 || hostile_layout; }
};

inline Shape shape(Input& in, int64_t max_batch, int64_t max_channels, int64_t max_side) {
  Shape s;
  s.shape.batch = in.size(max_batch);
  s.shape.channels = in.size(max_channels);
  s.shape.height = in.size(max_side);
  s.shape.width = in.size(max_side);
  const uint8_t layout = in.byte();
  s.shape.layout = layout < 250 ? layout % 2 : static_cast<int32_t>(layout) - 252;  // -2 .. 3
  s.hostile_layout = s.shape.layout != LOL_LAYOUT_NCHW && s.shape.layout != LOL_LAYOUT_NHWC;
  s.count = valid_count(s.shape.batch, s.shape.channels, s.shape.height, s.shape.width);
  return s;
}

// lol_options: mostly sane values, sometimes any. `sane` says whether every value is in the
// range where results must be finite (value range within +-1e3, lambda <= 1e3, ...).
inline lol_options options(Input& in, bool* sane) {
  lol_options o;
  lol_options_default(&o);
  const uint8_t how = in.byte();
  bool ok = true;
  if (how >= 8) {
    o.value_lo = in.number(-2.0f, 0.0f);
    o.value_hi = in.number(0.1f, 2.0f);
    o.gradient_operator = in.integer(0, 1);
    o.edge_threshold = in.number(0.0f, 0.5f);
    o.cone_sharpness = in.number(0.01f, 1.0f);
    o.sigma_gate = in.number(0.1f, 2.0f);
    o.lambda = in.number(0.0f, 1.0f);
    o.reduction = in.integer(0, 1);
    o.num_threads = in.integer(0, 3);
    o.check_finite = in.integer(0, 1);
    ok = std::fabs(o.value_lo) <= 1e3f && std::fabs(o.value_hi) <= 1e3f &&
         o.value_hi - o.value_lo >= 1e-3f && o.lambda <= 1e3f && o.sigma_gate >= 1e-3f &&
         o.cone_sharpness >= 1e-6f;
  }
  if (how == 1) o.struct_size = in.u32();
  if (sane) *sane = ok && how != 1;
  return o;
}

// Fills a tensor from the input: values within the frames' range (a little beyond it), two-level
// "sprites", one constant, or any 32 bits. Sets *bounded when every value is finite and within
// 1.25 ranges of [lo, hi].
inline void fill(Input& in, std::vector<float>& x, float lo, float hi, bool* bounded) {
  const uint8_t mode = in.byte() % 4;
  const float span = std::isfinite(hi - lo) ? hi - lo : 2.0f;
  bool ok = std::isfinite(lo) && std::isfinite(hi) && hi > lo;
  if (mode == 0) {
    for (float& v : x)
      v = lo + span * (static_cast<float>(in.byte()) / 255.0f * 1.5f - 0.25f);
  } else if (mode == 1) {
    uint64_t bits = 0;
    for (size_t k = 0; k < x.size(); ++k) {
      if (k % 64 == 0) bits = in.u64();
      x[k] = (bits >> (k % 64)) & 1 ? hi : lo;
    }
  } else if (mode == 2) {
    const float v = in.number(lo, hi);
    for (float& e : x)
      e = v;
    ok = ok && std::isfinite(v) && v >= lo - span && v <= hi + span;
  } else {
    for (float& v : x)
      v = in.bits();
    ok = false;
  }
  if (bounded) *bounded = ok;
}

// Buffers are filled with this NaN payload, which no computation here produces, so that a
// write to an output is seen.
constexpr uint32_t kSentinelBits = 0x7fc0dead;

inline std::vector<float> sentinels(int64_t n) {
  float v;
  std::memcpy(&v, &kSentinelBits, sizeof v);
  return std::vector<float>(static_cast<size_t>(n), v);
}

inline bool untouched(const float* x, int64_t n) {
  for (int64_t k = 0; k < n; ++k) {
    if (std::memcmp(x + k, &kSentinelBits, sizeof(float)) != 0) return false;
  }
  return true;
}

inline bool all_finite(const float* x, int64_t n) {
  for (int64_t k = 0; k < n; ++k) {
    if (!std::isfinite(x[k])) return false;
  }
  return true;
}

// The bytes lol_mask_estimator_save writes for e, which must succeed and fill what it asked for.
inline std::vector<uint8_t> save(const lol_mask_estimator* e) {
  size_t size = 0;
  require(lol_mask_estimator_save(e, nullptr, 0, &size) == LOL_OK, "save (size) failed");
  std::vector<uint8_t> bytes(size);
  size_t written = 0;
  require(lol_mask_estimator_save(e, bytes.data(), size, &written) == LOL_OK && written == size,
          "save failed");
  return bytes;
}

// A status is fine unless it is LOL_ERR_INTERNAL or unknown; a failure's message must start
// with the function's name.
inline void check_status(int status, const char* api) {
  require(status >= LOL_OK && status < LOL_ERR_INTERNAL, "unexpected status",
          std::string(api) + " returned " + std::to_string(status));
  if (status != LOL_OK) {
    const std::string message = lol_last_error();
    require(message.rfind(std::string(api) + ": ", 0) == 0, "message does not name the function",
            api);
  }
}

// The same tensor in the other layout.
inline std::vector<float> other_layout(const std::vector<float>& x, const lol_shape& s) {
  std::vector<float> y(x.size());
  const int64_t c = s.channels, n = s.height * s.width;
  for (int64_t b = 0; b < s.batch; ++b) {
    for (int64_t ic = 0; ic < c; ++ic) {
      for (int64_t p = 0; p < n; ++p) {
        const int64_t nchw = (b * c + ic) * n + p, nhwc = (b * n + p) * c + ic;
        if (s.layout == LOL_LAYOUT_NCHW) {
          y[static_cast<size_t>(nhwc)] = x[static_cast<size_t>(nchw)];
        } else {
          y[static_cast<size_t>(nchw)] = x[static_cast<size_t>(nhwc)];
        }
      }
    }
  }
  return y;
}

inline bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace lol_fuzz
