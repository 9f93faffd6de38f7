// The scans behind check_finite (src/check.cpp). Included by target_impl.inl inside a per-target
// namespace.

// Whether every float of data[0, count) has a magnitude whose bits are below limit_bits (at most
// 0x7f800000, the bits of Inf): NaN and Inf always fail, and with a smaller limit so do the
// finite floats from it up. Bits, not float compares: exact whatever the caller's floating-point
// modes. With the sign cleared the bits are below 2^31, so a signed compare orders them.
inline bool all_magnitudes_below(const float* data, int64_t count, uint32_t limit_bits) noexcept {
  constexpr uint32_t kMagnitude = 0x7fffffffu;
  uint32_t any_beyond = 0;
  int64_t k = 0;
#ifdef LOL_TARGET_ARCH
  using I = xsimd::batch<int32_t, LOL_TARGET_ARCH>;
  const I magnitude(static_cast<int32_t>(kMagnitude));
  const I last_allowed(static_cast<int32_t>(limit_bits - 1));
  const I none(0);
  I seen = none;  // all ones in the lanes where a float at or beyond the limit was seen
  auto scan = [&](int64_t j) LOL_INLINE_LAMBDA {
    const I bits = xsimd::bitwise_cast<I>(V::load(data + j)) & magnitude;
    seen = seen | xsimd::select(bits > last_allowed, I(-1), none);
  };
  // The frames stream in from beyond L2, where the hardware's prefetch alone leaves the scan at
  // about half the bandwidth of c = a + b: a software prefetch kPrefetchAhead floats (8 KB) ahead
  // made the loss with gradient 0.977-0.991x at (32, 3, 64, 64), r = 4, and 0.96x at
  // (8, 3, 256, 256) (Zen 5; 1-4 KB ahead 0.98-0.99x, 32 KB 0.99-1.0x). Never beyond the data.
  constexpr int64_t kPrefetchAhead = 2048;
  for (; k + V::width <= count - kPrefetchAhead; k += V::width) {
    __builtin_prefetch(data + k + kPrefetchAhead);
    scan(k);
  }
  for (; k + V::width <= count; k += V::width)
    scan(k);
  any_beyond = xsimd::any(seen != none) ? 1u : 0u;
#endif
  for (; k < count; ++k) {
    uint32_t bits;
    __builtin_memcpy(&bits, data + k, sizeof bits);
    any_beyond |= static_cast<uint32_t>((bits & kMagnitude) >= limit_bits);
  }
  return any_beyond == 0;
}
