#include "check.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "dispatch.hpp"
#include "parallel.hpp"

namespace lol::detail {

void fail(Status status, const char* api, const std::string& message) {
  throw Error(status, std::string(api) + ": " + message);
}

std::string show(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

int64_t check_shape(const char* api, const Shape& shape) {
  const struct {
    int64_t value;
    const char* name;
  } sizes[] = {{shape.batch, "shape.batch"},
               {shape.channels, "shape.channels"},
               {shape.height, "shape.height"},
               {shape.width, "shape.width"}};
  for (const auto& size : sizes) {
    if (size.value <= 0) {
      fail(Status::shape, api,
           std::string(size.name) + " = " + std::to_string(size.value) + ", must be > 0");
    }
  }
  constexpr int64_t kMaxSide = std::numeric_limits<int32_t>::max();
  if (shape.height > kMaxSide || shape.width > kMaxSide) {
    fail(Status::shape, api,
         "shape.height = " + std::to_string(shape.height) +
             ", shape.width = " + std::to_string(shape.width) + ": each must be < 2^31");
  }
  const auto layout = static_cast<int32_t>(shape.layout);
  if (layout != 0 && layout != 1) {
    fail(Status::invalid_argument, api,
         "shape.layout = " + std::to_string(layout) + ", must be 0 (NCHW) or 1 (NHWC)");
  }
  int64_t count = 1;
  for (const auto& size : sizes) {
    if (__builtin_mul_overflow(count, size.value, &count)) count = -1;
    if (count < 0) break;
  }
  int64_t bytes = 0;
  if (count < 0 || __builtin_mul_overflow(count, static_cast<int64_t>(sizeof(float)), &bytes) ||
      bytes > kMaxBufferBytes) {
    fail(Status::shape, api,
         "shape (" + std::to_string(shape.batch) + ", " + std::to_string(shape.channels) + ", " +
             std::to_string(shape.height) + ", " + std::to_string(shape.width) +
             ") has more float32 elements than memory can address (at most 2^56 bytes)");
  }
  return count;
}

namespace {
void require(bool ok, const char* api, const char* name, double value, const char* rule) {
  if (!ok) {
    fail(Status::invalid_argument, api, std::string(name) + " = " + show(value) + ", " + rule);
  }
}
void require_int(bool ok, const char* api, const char* name, int64_t value, const char* rule) {
  if (!ok) {
    fail(Status::invalid_argument, api,
         std::string(name) + " = " + std::to_string(value) + ", " + rule);
  }
}
}  // namespace

void check_options(const char* api, const Options& o) {
  require(std::isfinite(o.value_lo), api, "options.value_lo", o.value_lo, "must be finite");
  require(std::isfinite(o.value_hi), api, "options.value_hi", o.value_hi, "must be finite");
  if (!(o.value_lo < o.value_hi)) {
    fail(Status::invalid_argument, api,
         "options.value_lo = " + show(o.value_lo) + ", options.value_hi = " + show(o.value_hi) +
             ": value_lo must be < value_hi");
  }
  // E squares the operator's responses in float: within these bounds the square of a full-range
  // step (32 (hi - lo)^2 at most, Sobel) stays finite, and that of the default dead zone's edge
  // (0.025 (hi - lo), central differences) a normal float, so E is the same for every range.
  const double range = static_cast<double>(o.value_hi) - static_cast<double>(o.value_lo);
  require(range >= 1e-16 && range <= 1e16, api, "options.value_hi - options.value_lo", range,
          "must be in [1e-16, 1e16]");
  const auto op = static_cast<int32_t>(o.gradient_operator);
  require_int(op == 0 || op == 1, api, "options.gradient_operator", op,
              "must be 0 (Sobel) or 1 (central)");
  require(o.edge_threshold >= 0.0f && o.edge_threshold < 1.0f, api, "options.edge_threshold",
          o.edge_threshold, "must be in [0, 1)");
  require(o.cone_sharpness > 0.0f && o.cone_sharpness <= 1.0f, api, "options.cone_sharpness",
          o.cone_sharpness, "must be in (0, 1]");
  require(std::isfinite(o.sigma_gate) && o.sigma_gate > 0.0f, api, "options.sigma_gate",
          o.sigma_gate, "must be finite and > 0");
  require(std::isfinite(o.lambda) && o.lambda >= 0.0f, api, "options.lambda", o.lambda,
          "must be finite and >= 0");
  const auto reduction = static_cast<int32_t>(o.reduction);
  require_int(reduction == 0 || reduction == 1, api, "options.reduction", reduction,
              "must be 0 (mean) or 1 (sum)");
  require_int(o.num_threads >= 0, api, "options.num_threads", o.num_threads,
              "must be >= 0 (0 = all cores)");
}

void check_not_null(const char* api, const void* pointer, const char* name) {
  if (pointer == nullptr) fail(Status::invalid_argument, api, std::string(name) + " is null");
}

void check_radius(const char* api, int64_t radius, const char* name) {
  if (radius < 0) {
    fail(Status::invalid_argument, api,
         std::string(name) + " = " + std::to_string(radius) + ", must be >= 0");
  }
}

namespace {
// Names the first element that is NaN or Inf (Status::nonfinite) or, finite, beyond
// +-max_magnitude (Status::invalid_argument). The scan compares the magnitudes' bits with those
// of the float after max_magnitude (Inf's for FLT_MAX), in chunks over the workers when there are
// several (a per-target kernel, src/kernels/finite_kernels.inl); the culprit is located only on
// failure, the first one whatever the thread count.
void check_magnitudes(const char* api, const float* data, int64_t count, const char* name,
                      int workers, float max_magnitude) {
  uint32_t limit_bits;
  std::memcpy(&limit_bits, &max_magnitude, sizeof limit_bits);
  limit_bits += 1;
  const auto& k = kernels();
  constexpr int64_t kChunk = int64_t{1} << 16;
  const int64_t chunks = (count + kChunk - 1) / kChunk;
  bool beyond_seen = false;
  if (workers <= 1 || chunks <= 1) {
    beyond_seen = !k.all_magnitudes_below(data, count, limit_bits);
  } else {
    std::atomic<bool> beyond{false};
    parallel_for(chunks, workers < chunks ? workers : static_cast<int>(chunks),
                 [&](int64_t chunk, int) {
                   const int64_t start = chunk * kChunk;
                   const int64_t n = count - start < kChunk ? count - start : kChunk;
                   if (!k.all_magnitudes_below(data + start, n, limit_bits)) {
                     beyond.store(true, std::memory_order_relaxed);
                   }
                 });
    beyond_seen = beyond.load();
  }
  if (!beyond_seen) return;
  auto element = [&](int64_t i) {
    return std::string(name) + "[" + std::to_string(i) + "] = " + show(data[i]);
  };
  for (int64_t i = 0; i < count; ++i) {
    if (!std::isfinite(data[i])) fail(Status::nonfinite, api, element(i) + " (check_finite is on)");
    if (std::fabs(data[i]) > max_magnitude) {
      fail(Status::invalid_argument, api,
           element(i) +
               ": frames must lie within +-2^124 (about 2.1e37), beyond which the Sobel sums of "
               "E overflow (check_finite is on)");
    }
  }
}
}  // namespace

void check_finite(const char* api, const float* data, int64_t count, const char* name,
                  int workers) {
  check_magnitudes(api, data, count, name, workers, std::numeric_limits<float>::max());
}

void check_frame(const char* api, const float* data, int64_t count, const char* name, int workers) {
  check_magnitudes(api, data, count, name, workers, kMaxFrameMagnitude);
}

void check_no_overlap(const char* api, std::initializer_list<Buffer> outputs,
                      std::initializer_list<Buffer> inputs) {
  auto overlaps = [](const Buffer& x, const Buffer& y) {
    const auto x0 = reinterpret_cast<uintptr_t>(x.data), y0 = reinterpret_cast<uintptr_t>(y.data);
    return x0 < y0 + static_cast<uintptr_t>(y.bytes) && y0 < x0 + static_cast<uintptr_t>(x.bytes);
  };
  for (auto out = outputs.begin(); out != outputs.end(); ++out) {
    if (out->data == nullptr) continue;
    for (const Buffer& in : inputs) {
      if (in.data != nullptr && overlaps(*out, in)) {
        fail(Status::invalid_argument, api,
             std::string(out->name) + " overlaps the input " + in.name +
                 ": outputs need their own memory");
      }
    }
    for (auto other = outputs.begin(); other != out; ++other) {
      if (other->data != nullptr && overlaps(*out, *other)) {
        fail(Status::invalid_argument, api,
             std::string(out->name) + " overlaps the output " + other->name);
      }
    }
  }
}

}  // namespace lol::detail
