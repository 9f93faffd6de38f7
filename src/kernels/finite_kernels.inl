// The scan behind check_finite (src/check.cpp). Included by target_impl.inl inside a per-target
// namespace.

// Whether no float of data[0, count) is NaN or Inf: the floats whose exponent bits are all ones.
// Bits, not float compares: exact whatever the caller's floating-point modes.
inline bool all_finite_floats(const float* data, int64_t count) noexcept {
  constexpr uint32_t kExponent = 0x7f800000u;
  uint32_t any_nonfinite = 0;
  int64_t k = 0;
#ifdef LOL_TARGET_ARCH
  using U = xsimd::batch<uint32_t, LOL_TARGET_ARCH>;
  const U exponent(kExponent);
  U seen(0u);  // the lanes' exponent bits where they were all ones, OR-ed
  for (; k + V::width <= count; k += V::width) {
    const U bits = xsimd::bitwise_cast<U>(V::load(data + k)) & exponent;
    seen = seen | xsimd::select(bits == exponent, exponent, U(0u));
  }
  any_nonfinite = xsimd::any(seen != U(0u)) ? 1u : 0u;
#endif
  for (; k < count; ++k) {
    uint32_t bits;
    __builtin_memcpy(&bits, data + k, sizeof bits);
    any_nonfinite |= static_cast<uint32_t>((bits & kExponent) == kExponent);
  }
  return any_nonfinite == 0;
}
