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
  for (; k + V::width <= count; k += V::width) {
    const I bits = xsimd::bitwise_cast<I>(V::load(data + k)) & magnitude;
    seen = seen | xsimd::select(bits > last_allowed, I(-1), none);
  }
  any_beyond = xsimd::any(seen != none) ? 1u : 0u;
#endif
  for (; k < count; ++k) {
    uint32_t bits;
    __builtin_memcpy(&bits, data + k, sizeof bits);
    any_beyond |= static_cast<uint32_t>((bits & kMagnitude) >= limit_bits);
  }
  return any_beyond == 0;
}
