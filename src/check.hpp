// Argument checks shared by every entry point. Each throws lol::Error whose message starts with
// the calling API's name and names the argument and its value. All run before any output is
// written.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>

#include "lol/error.hpp"
#include "lol/types.hpp"

namespace lol::detail {

[[noreturn]] void fail(Status status, const char* api, const std::string& message);

// "0.5", "nan", "-inf": a float as a message shows it.
std::string show(double value);

// The largest buffer that can exist: x86-64 addresses have at most 57 bits (5-level paging), and
// the kernel takes the upper half. Sizes of larger buffers (a caller's tensor, a workspace) are
// rejected before anything is read or allocated.
constexpr int64_t kMaxBufferBytes = int64_t{1} << 56;

// Checks every size and the layout; returns B*C*H*W. Sizes must be > 0, H and W < 2^31, and the
// tensor's byte size at most kMaxBufferBytes (Status::shape otherwise).
int64_t check_shape(const char* api, const Shape& shape);

// Checks every option's range (Status::invalid_argument).
void check_options(const char* api, const Options& options);

void check_not_null(const char* api, const void* pointer, const char* name);
void check_radius(const char* api, int64_t radius, const char* name);

// Status::nonfinite naming the first NaN/Inf element, its index and value. With workers > 1 the
// scan is split over threads (large tensors); the message is the same.
void check_finite(const char* api, const float* data, int64_t count, const char* name,
                  int workers = 1);

// The largest magnitude a frame may hold: E's Sobel sums reach 8 times it (2^127), which stays
// finite, so E is 1 and its gradient 0 where the squares overflow; beyond, inf - inf gives NaN.
constexpr float kMaxFrameMagnitude = 0x1p124f;

// check_finite for a frame E is taken of (pred, prev, next, x): it names the first element that
// is NaN or Inf (Status::nonfinite) or beyond +-kMaxFrameMagnitude (Status::invalid_argument).
void check_frame(const char* api, const float* data, int64_t count, const char* name,
                 int workers = 1);

// A buffer an entry point reads or writes; null buffers are skipped.
struct Buffer {
  const void* data;
  int64_t bytes;
  const char* name;
};
// No output may overlap an input or another output (Status::invalid_argument).
void check_no_overlap(const char* api, std::initializer_list<Buffer> outputs,
                      std::initializer_list<Buffer> inputs);

}  // namespace lol::detail
