// The arithmetic the kernels are written in, once, for a scalar lane (ScalarOps) and for an xsimd
// batch (VectorOps<Arch>). Included inside a per-target namespace by target_impl.inl, so that no
// inline function compiled with one target's flags can be picked by the linker for another.
//
// Both flavours do the same IEEE operations in the same order (the library is built with
// -ffp-contract=off), so every elementwise kernel gives the same bits on every target; only
// reductions (sums) differ in their order.

struct ScalarOps {
  using F = float;
  using M = bool;
  static constexpr int64_t width = 1;
  static F load(const float* p) noexcept { return *p; }
  static void store(float* p, F v) noexcept { *p = v; }
  static F set(float v) noexcept { return v; }
  // The same operand order as x86's maxps / minps: the second operand wins ties and NaN.
  static F max(F a, F b) noexcept { return a > b ? a : b; }
  static F min(F a, F b) noexcept { return a < b ? a : b; }
  static F sqrt(F a) noexcept { return __builtin_sqrtf(a); }
  static F select(M m, F a, F b) noexcept { return m ? a : b; }
  static M both(M a, M b) noexcept { return a && b; }
  static float sum(F a) noexcept { return a; }
};

#ifdef LOL_TARGET_ARCH
template <class Arch>
struct VectorOps {
  using F = xsimd::batch<float, Arch>;
  using M = xsimd::batch_bool<float, Arch>;
  static constexpr int64_t width = static_cast<int64_t>(F::size);
  static F load(const float* p) noexcept { return F::load_unaligned(p); }
  static void store(float* p, F v) noexcept { v.store_unaligned(p); }
  static F set(float v) noexcept { return F(v); }
  static F max(F a, F b) noexcept { return xsimd::max(a, b); }
  static F min(F a, F b) noexcept { return xsimd::min(a, b); }
  static F sqrt(F a) noexcept { return xsimd::sqrt(a); }
  static F select(M m, F a, F b) noexcept { return xsimd::select(m, a, b); }
  static M both(M a, M b) noexcept { return a && b; }
  // Lanes added in index order (xsimd 8.1's hadd needs AVX512DQ and fixes no order).
  static float sum(F a) noexcept {
    alignas(64) float lanes[F::size];
    a.store_aligned(lanes);
    float total = 0.0f;
    for (float lane : lanes)
      total += lane;
    return total;
  }
};
using V = VectorOps<LOL_TARGET_ARCH>;
#else
using V = ScalarOps;
#endif

// An int32 index as the bits of a float lane, so that indices ride along the float selects.
inline float index_bits(int64_t index) noexcept {
  const int32_t i = static_cast<int32_t>(index);
  float f;
  __builtin_memcpy(&f, &i, sizeof f);
  return f;
}

// Calls body(ops, j) for j in [0, n): full vectors of V first, then scalar lanes.
template <class Body>
inline void for_each_lane(int64_t n, Body&& body) noexcept {
  int64_t j = 0;
  if constexpr (V::width > 1) {
    for (; j + V::width <= n; j += V::width)
      body(V{}, j);
  }
  for (; j < n; ++j)
    body(ScalarOps{}, j);
}

inline int64_t min_i64(int64_t a, int64_t b) noexcept {
  return a < b ? a : b;
}
inline int64_t max_i64(int64_t a, int64_t b) noexcept {
  return a > b ? a : b;
}
