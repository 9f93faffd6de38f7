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
  // Lane numbers 0, 1, ... as floats; and a float holding a whole number < 2^24 turned into the
  // int32 bit pattern that index_bits() stores.
  static F iota() noexcept { return 0.0f; }
  // total + value where the index bits of a and b are equal, else total. Compared as integers:
  // index bits are denormal floats, which a caller's denormals-are-zero mode would make all equal.
  // For any total but -0 (sums from +0 never are) this is total + (equal ? value : +0).
  static F add_where_index_equal(F total, F a, F b, F value) noexcept {
    return __builtin_memcmp(&a, &b, sizeof a) == 0 ? total + value : total;
  }
  // Bit l set when lane l is nonzero: NaN is nonzero, -0 is not.
  static uint32_t nonzero_lanes(F a) noexcept { return a == 0.0f ? 0u : 1u; }
  static F to_index_bits(F whole) noexcept {
    const int32_t i = static_cast<int32_t>(whole);
    float f;
    __builtin_memcpy(&f, &i, sizeof f);
    return f;
  }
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
  static F iota() noexcept {
    alignas(64) static constexpr float lanes[16] = {0, 1, 2,  3,  4,  5,  6,  7,
                                                    8, 9, 10, 11, 12, 13, 14, 15};
    static_assert(F::size <= 16, "iota() covers up to 16 lanes");
    return F::load_aligned(lanes);
  }
  // Bit l set when lane l is nonzero: NaN is nonzero, -0 is not (the complement of == 0, since
  // xsimd's != is an ordered compare on AVX2 and AVX-512: false for NaN).
  static uint32_t nonzero_lanes(F a) noexcept {
    static_assert(F::size == 4 || F::size == 8 || F::size == 16, "SSE2, AVX2 or AVX-512");
    const typename M::register_type zero = a == F(0.0f);
    constexpr uint32_t all = (1u << F::size) - 1;
    if constexpr (F::size == 4) {
      return ~static_cast<uint32_t>(_mm_movemask_ps(zero)) & all;
    } else if constexpr (F::size == 8) {
      return ~static_cast<uint32_t>(_mm256_movemask_ps(zero)) & all;
    } else {
      return ~static_cast<uint32_t>(zero) & all;  // an AVX-512 mask register
    }
  }
  static F to_index_bits(F whole) noexcept { return xsimd::bitwise_cast<F>(xsimd::to_int(whole)); }
  // One masked add where the target has mask registers: the select is on floats, so that the
  // compiler can fold it into the add (merging into total) instead of adding, then blending.
  static F add_where_index_equal(F total, F a, F b, F value) noexcept {
    using I = xsimd::batch<int32_t, Arch>;
    const auto equal = xsimd::bool_cast(xsimd::bitwise_cast<I>(a) == xsimd::bitwise_cast<I>(b));
    return xsimd::select(equal, total + value, total);
  }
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

// Calls body(ops, j) for j in [0, n): full vectors of V first, then scalar lanes. Always inlined:
// out of line, the body would reload the pointers it captures after every vector store (the
// intrinsics' vector types may alias anything).
#define LOL_ALWAYS_INLINE __attribute__((always_inline)) inline
// The same for a lambda, written after its parameters (the window scans' bodies, and the arrays
// of vectors they hold, stay in registers only when inlined).
#define LOL_INLINE_LAMBDA __attribute__((always_inline))
template <class Body>
LOL_ALWAYS_INLINE void for_each_lane(int64_t n, Body&& body) noexcept {
  int64_t j = 0;
  if constexpr (V::width > 1) {
    for (; j + V::width <= n; j += V::width)
      body(V{}, j);
  }
  for (; j < n; ++j)
    body(ScalarOps{}, j);
}

// Calls body(ops, j, lanes) for j in [0, n), `lanes` (a std::integral_constant) vectors of ops at
// a time: four of V while they fit, then one, then scalar lanes. For kernels whose every vector is
// a chain of dependent operations (window scans): four independent chains hide their latency.
template <class Body>
LOL_ALWAYS_INLINE void for_each_lane_group(int64_t n, Body&& body) noexcept {
  int64_t j = 0;
  for (; j + 4 * V::width <= n; j += 4 * V::width)
    body(V{}, j, std::integral_constant<int64_t, 4>{});
  if constexpr (V::width > 1) {
    for (; j + V::width <= n; j += V::width)
      body(V{}, j, std::integral_constant<int64_t, 1>{});
  }
  for (; j < n; ++j)
    body(ScalarOps{}, j, std::integral_constant<int64_t, 1>{});
}

// The fewest lanes left over at the end of a row for which one more vector, moved back to end at
// the row's end, is used instead of doing them one by one. Zen 3 (AVX2), against scalar tails:
// for seven lanes the loss took 0.72x and the dilation 0.80-0.92x, for three 0.94x and
// 0.94-1.0x, for two the loss 0.98x; for one 1.0-1.04x (benchmarks/performance_notes.md).
constexpr int64_t kOverlapMinLanes = 2;
// Whether the lanes [done, n) left over after whole vectors from 0 go in one more vector moved
// back to n - V::width (there is a vector's worth before them, and enough of them).
constexpr bool overlap_tail(int64_t done, int64_t n) noexcept {
  return V::width > 1 && done > 0 && n - done >= kOverlapMinLanes;
}

// for_each_lane and for_each_lane_group with the scalar lanes at the end replaced by one more
// vector, moved back to end at n, which does some lanes a second time: for bodies whose every lane
// writes only its own outputs, computed from inputs the loop does not write (no sums, no
// read-modify-write), so that a lane done twice writes the same bits twice. Each lane computes
// what a scalar lane would, bit for bit (the cross-target tests), so the results are those of the
// scalar tail; a row of 63 floats is 8 vectors instead of 7 and 7 scalar lanes. Fewer than
// kOverlapMinLanes lanes left over, or n under one vector, stay scalar.
template <class Body>
LOL_ALWAYS_INLINE void for_each_lane_overlap(int64_t n, Body&& body) noexcept {
  int64_t j = 0;
  if constexpr (V::width > 1) {
    for (; j + V::width <= n; j += V::width)
      body(V{}, j);
    if (overlap_tail(j, n)) {
      body(V{}, n - V::width);
      return;
    }
  }
  for (; j < n; ++j)
    body(ScalarOps{}, j);
}
template <class Body>
LOL_ALWAYS_INLINE void for_each_lane_group_overlap(int64_t n, Body&& body) noexcept {
  int64_t j = 0;
  for (; j + 4 * V::width <= n; j += 4 * V::width)
    body(V{}, j, std::integral_constant<int64_t, 4>{});
  if constexpr (V::width > 1) {
    for (; j + V::width <= n; j += V::width)
      body(V{}, j, std::integral_constant<int64_t, 1>{});
    if (overlap_tail(j, n)) {
      body(V{}, n - V::width, std::integral_constant<int64_t, 1>{});
      return;
    }
  }
  for (; j < n; ++j)
    body(ScalarOps{}, j, std::integral_constant<int64_t, 1>{});
}

constexpr int64_t min_i64(int64_t a, int64_t b) noexcept {
  return a < b ? a : b;
}
constexpr int64_t max_i64(int64_t a, int64_t b) noexcept {
  return a > b ? a : b;
}

#ifdef LOL_TARGET_AVX512
// AVX-512 alone (the rows kept in registers by E, its backward and the dilation's row pass):
// lane l is lane l + kShift of cur, then next's (0 <= kShift <= 16), one valignd; of floats or of
// 32-bit integers.
template <int64_t kShift>
LOL_ALWAYS_INLINE __m512i lanes_ahead(__m512i cur, __m512i next) noexcept {
  if constexpr (kShift == 0) {
    return cur;
  } else if constexpr (kShift == 16) {
    return next;
  } else {
    return _mm512_alignr_epi32(next, cur, kShift);
  }
}
// 0, 1, .. 15: each lane's index (the AVX2 twin is in dilate_kernels.inl).
LOL_ALWAYS_INLINE __m512i lane_indices() noexcept {
  return _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
}
template <int64_t kShift>
LOL_ALWAYS_INLINE __m512 lanes_ahead(__m512 cur, __m512 next) noexcept {
  return _mm512_castsi512_ps(
      lanes_ahead<kShift>(_mm512_castps_si512(cur), _mm512_castps_si512(next)));
}

// The lanes `lanes` of the vector at p (the others from `fill`, or left as they are in memory),
// by a plain load or store when that is every lane. On the Zen 5 machine, with plain ones at the
// ends of rows that are whole vectors (the dilation's row passes, the seed listing), the loss at
// (32, 3, 64, 64) took 0.97-0.99x at r = 4 and lol_dilate of a 64 x 64 plane 0.84x at r = 1.
// Masked ones issue at the plain ones' rate, but take longer when something waits on them: a
// chain of dependent loads took 4.1 ns a link masked against 3.5 plain, a load of the vector a
// store had just written 7.5 ns after a masked store against 5.3 after a plain one.
LOL_ALWAYS_INLINE __m512 load_lanes(__m512 fill, __mmask16 lanes, const float* p) noexcept {
  return lanes == 0xffff ? _mm512_loadu_ps(p) : _mm512_mask_loadu_ps(fill, lanes, p);
}
// The same for 32-bit integers (index bit patterns in float slots), the other lanes 0.
LOL_ALWAYS_INLINE __m512i load_lanes_epi32(__mmask16 lanes, const float* p) noexcept {
  return lanes == 0xffff ? _mm512_loadu_si512(p) : _mm512_maskz_loadu_epi32(lanes, p);
}
LOL_ALWAYS_INLINE void store_lanes(float* p, __mmask16 lanes, __m512 v) noexcept {
  if (lanes == 0xffff) {
    _mm512_storeu_ps(p, v);
  } else {
    _mm512_mask_storeu_ps(p, lanes, v);
  }
}
#endif
