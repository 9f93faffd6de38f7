// Kernels of the estimators' chessboard distance transform and of the exact radius's maximum
// (src/transition.cpp). Included by target_impl.inl inside a per-target namespace.
//
// The transform is two raster passes over the 8-neighbourhood. Forward, row by row from the top:
// d = min(d, min(up[j-1], up[j], up[j+1]) + 1) (independent across j), then left to right
// d[j] = min(d[j], d[j-1] + 1). Backward, from the bottom: the same with the row below, then
// right to left. The left-to-right recurrence is a min-plus prefix scan: d[j] = j + min over k <= j
// of (d[k] - k), so the vector targets take a prefix minimum of a = d - j inside each vector
// (log2(lanes) shift-and-min steps) and carry the last lane into the next vector; right to left
// is the suffix minimum of d + j. Distances are integers, so every target gives the same values.

inline int32_t min_i32(int32_t a, int32_t b) noexcept {
  return a < b ? a : b;
}

// min(nb[j-1], nb[j], nb[j+1]), clipped at the row's ends.
inline int32_t distance_neighbours(const int32_t* nb, int64_t j, int64_t w) noexcept {
  int32_t m = nb[j];
  if (j > 0) m = min_i32(nb[j - 1], m);
  if (j + 1 < w) m = min_i32(nb[j + 1], m);
  return m;
}

#ifdef LOL_TARGET_ARCH
using DistanceBatch = xsimd::batch<int32_t, LOL_TARGET_ARCH>;
using DistanceLanes = xsimd::batch<uint32_t, LOL_TARGET_ARCH>;
constexpr uint32_t kDistanceLanes = static_cast<uint32_t>(DistanceBatch::size);
static_assert(DistanceBatch::size == V::width, "int32 and float batches have the same lanes");

// Swizzle patterns. Lane i takes lane i - K, or lane 0 where there is none: in a prefix minimum
// lane 0 belongs to every lane's prefix, so taking it again changes nothing (and the mirror image
// for the suffix minimum).
template <uint32_t K>
struct FromLeft {
  static constexpr uint32_t get(std::size_t i, std::size_t) {
    return i >= K ? static_cast<uint32_t>(i - K) : 0u;
  }
};
template <uint32_t K>
struct FromRight {
  static constexpr uint32_t get(std::size_t i, std::size_t n) {
    return static_cast<uint32_t>(i + K < n ? i + K : n - 1);
  }
};
template <uint32_t Lane>
struct IsLane {
  static constexpr bool get(std::size_t i, std::size_t) { return i == Lane; }
};
template <uint32_t Lane>
struct Broadcast {
  static constexpr uint32_t get(std::size_t, std::size_t) { return Lane; }
};

template <uint32_t K = 1>
inline DistanceBatch prefix_min(DistanceBatch a) noexcept {
  if constexpr (K < kDistanceLanes) {
    a = xsimd::min(a, xsimd::swizzle(a, xsimd::make_batch_constant<DistanceLanes, FromLeft<K>>()));
    return prefix_min<2 * K>(a);
  } else {
    return a;
  }
}

template <uint32_t K = 1>
inline DistanceBatch suffix_min(DistanceBatch a) noexcept {
  if constexpr (K < kDistanceLanes) {
    a = xsimd::min(a, xsimd::swizzle(a, xsimd::make_batch_constant<DistanceLanes, FromRight<K>>()));
    return suffix_min<2 * K>(a);
  } else {
    return a;
  }
}

inline DistanceBatch distance_iota(int64_t start) noexcept {
  alignas(64) static constexpr int32_t lanes[16] = {0, 1, 2,  3,  4,  5,  6,  7,
                                                    8, 9, 10, 11, 12, 13, 14, 15};
  static_assert(kDistanceLanes <= 16, "the lane numbers cover up to 16 lanes");
  return DistanceBatch::load_aligned(lanes) + DistanceBatch(static_cast<int32_t>(start));
}
#endif

// One pixel of the forward pass: the seed, the three neighbours above (when up is not null), the
// one on the left.
inline void distance_down_scalar(const float* e, const int32_t* up, int64_t from, int64_t w,
                                 int32_t cap, int32_t* row) noexcept {
  for (int64_t j = from; j < w; ++j) {
    int32_t d = e[j] > 0.0f ? 0 : cap;
    if (up) d = min_i32(d, distance_neighbours(up, j, w) + 1);
    if (j > 0) d = min_i32(d, row[j - 1] + 1);
    row[j] = d;
  }
}

// One pixel of the backward pass: the three neighbours below (when down is not null), the one on
// the right.
inline void distance_up_scalar(const int32_t* down, int64_t from, int64_t to, int64_t w,
                               int32_t* row) noexcept {
  for (int64_t j = to - 1; j >= from; --j) {
    int32_t d = row[j];
    if (down) d = min_i32(d, distance_neighbours(down, j, w) + 1);
    if (j + 1 < w) d = min_i32(d, row[j + 1] + 1);
    row[j] = d;
  }
}

#ifdef LOL_TARGET_ARCH
// min(nb[j-1], nb[j], nb[j+1]) for the lanes of the vector at j, clipped at the row's ends. The
// vector is loaded where the previous row's pass stored it, and its neighbours are swizzled in
// (plus one pixel on each side), rather than loaded across two of those stores: a load that
// straddles two recent stores cannot be forwarded from them, and stalls.
inline DistanceBatch distance_neighbours_vector(const int32_t* nb, int64_t j, int64_t w) noexcept {
  const DistanceBatch centre = DistanceBatch::load_unaligned(nb + j);
  DistanceBatch left =
      xsimd::swizzle(centre, xsimd::make_batch_constant<DistanceLanes, FromLeft<1>>());
  DistanceBatch right =
      xsimd::swizzle(centre, xsimd::make_batch_constant<DistanceLanes, FromRight<1>>());
  if (j > 0) {
    left = xsimd::select(xsimd::make_batch_bool_constant<DistanceBatch, IsLane<0>>(),
                         DistanceBatch(nb[j - 1]), left);
  }
  if (j + V::width < w) {
    right =
        xsimd::select(xsimd::make_batch_bool_constant<DistanceBatch, IsLane<kDistanceLanes - 1>>(),
                      DistanceBatch(nb[j + V::width]), right);
  }
  return xsimd::min(xsimd::min(left, centre), right);
}
#endif

// The chessboard distance from every pixel of an (h, w) plane to the nearest pixel with e > 0,
// capped at cap (every pixel gets cap when there is none). cap < INT32_MAX, so d + 1 never
// overflows; every value stays <= cap.
inline void chessboard_distance_plane(const float* e, int64_t h, int64_t w, int32_t cap,
                                      int32_t* distance) noexcept {
  int64_t vectors_end = 0;  // [0, vectors_end) in full vectors, the rest pixel by pixel
#ifdef LOL_TARGET_ARCH
  // The vector scans hold d - j and d + j in int32.
  if (w < (int64_t{1} << 30) && cap < (int32_t{1} << 30)) vectors_end = w / V::width * V::width;
  const DistanceBatch zero(0), capped(cap), one(1);
#endif
  for (int64_t i = 0; i < h; ++i) {
    int32_t* row = distance + i * w;
    const float* seed = e + i * w;
    const int32_t* up = i > 0 ? row - w : nullptr;
#ifdef LOL_TARGET_ARCH
    DistanceBatch carry(INT32_MAX);  // the prefix minimum of d - j so far
    for (int64_t j = 0; j < vectors_end; j += V::width) {
      const auto edge = xsimd::bool_cast(V::load(seed + j) > V::set(0.0f));
      DistanceBatch d = xsimd::select(edge, zero, capped);
      if (up) d = xsimd::min(d, distance_neighbours_vector(up, j, w) + one);
      const DistanceBatch index = distance_iota(j);
      const DistanceBatch a = xsimd::min(prefix_min(d - index), carry);
      (a + index).store_unaligned(row + j);
      carry = xsimd::swizzle(
          a, xsimd::make_batch_constant<DistanceLanes, Broadcast<kDistanceLanes - 1>>());
    }
#endif
    distance_down_scalar(seed, up, vectors_end, w, cap, row);
  }
  for (int64_t i = h - 1; i >= 0; --i) {
    int32_t* row = distance + i * w;
    const int32_t* down = i + 1 < h ? row + w : nullptr;
    distance_up_scalar(down, vectors_end, w, w, row);
#ifdef LOL_TARGET_ARCH
    if (vectors_end == 0) continue;
    // The suffix minimum of d + j so far.
    DistanceBatch carry(vectors_end < w ? row[vectors_end] + static_cast<int32_t>(vectors_end)
                                        : INT32_MAX);
    for (int64_t j = vectors_end - V::width; j >= 0; j -= V::width) {
      DistanceBatch d = DistanceBatch::load_unaligned(row + j);
      if (down) d = xsimd::min(d, distance_neighbours_vector(down, j, w) + one);
      const DistanceBatch index = distance_iota(j);
      const DistanceBatch b = xsimd::min(suffix_min(d + index), carry);
      (b - index).store_unaligned(row + j);
      carry = xsimd::swizzle(b, xsimd::make_batch_constant<DistanceLanes, Broadcast<0>>());
    }
#endif
  }
}

// The largest distance[p] over the pixels with target[p] > 0 (and, with a mask,
// mask[p] >= threshold); 0 when there is none.
inline int32_t max_distance_plane(const float* target, const int32_t* distance, const float* mask,
                                  float threshold, int64_t n) noexcept {
  int32_t largest = 0;
  int64_t p = 0;
#ifdef LOL_TARGET_ARCH
  DistanceBatch best(0);
  const DistanceBatch zero(0);
  const auto zero_f = V::set(0.0f), limit = V::set(threshold);
  for (; p + V::width <= n; p += V::width) {
    auto counted = V::load(target + p) > zero_f;
    if (mask) counted = counted && V::load(mask + p) >= limit;
    best = xsimd::max(best, xsimd::select(xsimd::bool_cast(counted),
                                          DistanceBatch::load_unaligned(distance + p), zero));
  }
  alignas(64) int32_t lanes[kDistanceLanes];
  best.store_aligned(lanes);
  for (int32_t lane : lanes)
    largest = lane > largest ? lane : largest;
#endif
  for (; p < n; ++p) {
    const bool counted = target[p] > 0.0f && (!mask || mask[p] >= threshold);
    const int32_t d = counted ? distance[p] : 0;
    largest = d > largest ? d : largest;
  }
  return largest;
}
