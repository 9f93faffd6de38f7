// Access to one (sample, channel) plane of a (B, C, H, W) tensor in either layout. Kernels work on
// contiguous (H, W) planes: NCHW planes are used in place, NHWC planes are copied in and out.
#pragma once

#include <cstdint>
#include <type_traits>

#include "lol/types.hpp"

namespace lol::detail {

struct Planes {
  int64_t channels, height, width;
  Layout layout;

  explicit Planes(const Shape& s)
      : channels(s.channels), height(s.height), width(s.width), layout(s.layout) {}

  int64_t plane_size() const { return height * width; }
  bool contiguous() const { return layout == Layout::nchw || channels == 1; }

  // Offset of plane `item` = b*C + c (NCHW: the plane's start; NHWC: element (b, c, 0, 0)).
  int64_t offset(int64_t item) const {
    return contiguous() ? item * plane_size()
                        : (item / channels) * plane_size() * channels + item % channels;
  }

  // The plane as a contiguous array: itself, or copied into `buffer`.
  const float* read(const float* tensor, int64_t item, float* buffer) const {
    const float* src = tensor + offset(item);
    if (contiguous()) return src;
    with_stride([&](auto stride) { gather<decltype(stride)::value>(src, plane_size(), buffer); });
    return buffer;
  }

  // Where to compute the plane: in place, or in `buffer` (then call write()).
  float* target(float* tensor, int64_t item, float* buffer) const {
    return contiguous() ? tensor + offset(item) : buffer;
  }
  void write(const float* plane, float* tensor, int64_t item) const {
    if (contiguous()) return;
    float* dst = tensor + offset(item);
    with_stride([&](auto stride) { scatter<decltype(stride)::value>(plane, plane_size(), dst); });
  }

 private:
  // f(std::integral_constant<int64_t, S>) with S = channels for 3 and 4 channels, else S = 0.
  template <class F>
  void with_stride(F&& f) const {
    switch (channels) {
      case 3:
        return f(std::integral_constant<int64_t, 3>{});
      case 4:
        return f(std::integral_constant<int64_t, 4>{});
      default:
        return f(std::integral_constant<int64_t, 0>{});
    }
  }
  // The strided copies. Stride 0 means `channels`; a constant stride (RGB, RGBA frames) lets the
  // compiler vectorise the gather: the loss on (32, 3, 64, 64) NHWC frames took 1.30-1.34x its
  // NCHW time with the stride in a variable, 1.20-1.22x with it a constant (medians of 200).
  template <int64_t Stride>
  void gather(const float* src, int64_t n, float* plane) const {
    const int64_t stride = Stride ? Stride : channels;
    for (int64_t p = 0; p < n; ++p)
      plane[p] = src[p * stride];
  }
  template <int64_t Stride>
  void scatter(const float* plane, int64_t n, float* dst) const {
    const int64_t stride = Stride ? Stride : channels;
    for (int64_t p = 0; p < n; ++p)
      dst[p * stride] = plane[p];
  }
};

}  // namespace lol::detail
