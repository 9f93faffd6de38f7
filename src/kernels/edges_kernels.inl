// Kernels of the boundary extractor E(x) (lol/edges.hpp): forward and vector-Jacobian product.
// Included by target_impl.inl inside a per-target namespace.
//
// Sobel is done separably, one row at a time, on replicate-padded rows of width W + 2 (on AVX-512
// the rows' vectors stay in registers instead, below):
//   s[j] = x[i-1][j] + 2 x[i][j] + x[i+1][j]   (vertical smoothing; central: s = x[i])
//   d[j] = x[i+1][j] - x[i-1][j]               (vertical difference)
//   gx = s[j+1] - s[j-1]         gy = d[j-1] + 2 d[j] + d[j+1]    (central: both halved, gy = d/2)
// with row and column indices clamped to the plane (replicate padding).

// E and, when gxq_row is not null, the backward's factors from kLanes vectors of gx and gy at
// columns j0, j0 + O::width, ...: their square roots issued together (see edges_plane).
template <class O, int64_t kLanes, class Store>
LOL_ALWAYS_INLINE void edges_finish(const EdgeParams& p, const typename O::F* gx,
                                    const typename O::F* gy, float* e_row, float* gxq_row,
                                    float* gyq_row, int64_t j0, Store store) noexcept {
  typename O::F norm[kLanes];
  for (int64_t u = 0; u < kLanes; ++u)
    norm[u] = O::sqrt(gx[u] * gx[u] + gy[u] * gy[u]);
  for (int64_t u = 0; u < kLanes; ++u) {
    const int64_t j = j0 + u * O::width;
    const auto ramp = (norm[u] - O::set(p.offset)) * O::set(p.ramp_scale);
    store(e_row + j, O::min(O::max(ramp, O::set(0.0f)), O::set(1.0f)));
    if (gxq_row) {
      // On the ramp (0 < E < 1) norm > 0, so norm >= the square root of the least denormal, above
      // FLT_MIN: the max leaves it as it is. Off the ramp the quotient is discarded (it may be
      // inf). Dividing by the max instead of by select(on_ramp, norm, 1) takes the ramp's
      // subtract, multiply and compares off the division's critical path: on the Zen 5 machine
      // the loss at (32, 3, 64, 64), r = 4, took 0.975-0.989x on sprites, 1.00x on noise.
      const auto on_ramp = O::both(ramp > O::set(0.0f), ramp < O::set(1.0f));
      const auto q = O::select(
          on_ramp,
          O::set(p.ramp_scale) / O::max(norm[u], O::set(std::numeric_limits<float>::min())),
          O::set(0.0f));
      store(gxq_row + j, gx[u] * q);
      store(gyq_row + j, gy[u] * q);
    }
  }
}

#ifdef LOL_TARGET_AVX512
// On AVX-512, E and its backward keep each row's intermediate vectors (s and d; the backward's
// products) in registers and take their neighbours one column left and right from the lanes of
// the vectors beside (one valignd each), instead of storing them into padded row buffers and
// loading those back one float off. A last vector of fewer than 16 columns is loaded and stored
// under a mask (kTail, its own instance: the whole-vector one is as it was). The same operations
// on the same values: the same bits. On the Zen 5 machine the loss at (32, 3, 64, 64) took 0.93x
// with E's forward so and about 0.90x with its backward too; at widths 45 and 65 0.93x and 0.97x.
// AVX2 has no one-instruction shift across its two halves (two each, one a cross-lane permute),
// and there the loss took 1.04x: it keeps the buffers, as SSE2 does.

static_assert(V::width == 16, "the AVX-512 target's vectors hold 16 floats");

// before's last lane, then cur's lanes but its last: each lane's left neighbour.
inline V::F lanes_shifted_right(V::F cur, V::F before) noexcept {
  return lanes_ahead<15>(before, cur);
}
// cur's lanes but its first, then after's first lane: each lane's right neighbour.
inline V::F lanes_shifted_left(V::F cur, V::F after) noexcept {
  return lanes_ahead<1>(cur, after);
}
inline V::F first_lane_everywhere(V::F v) noexcept {
  return _mm512_broadcastss_ps(_mm512_castps512_ps128(v));
}
inline V::F last_lane_everywhere(V::F v) noexcept {
  return _mm512_permutexvar_ps(_mm512_set1_epi32(15), v);
}

// s and d of a whole vector at column j, from the rows above, at and below.
LOL_ALWAYS_INLINE void vertical_in_registers(const float* up, const float* mid, const float* dn,
                                             int64_t j, bool central, V::F& s, V::F& d) noexcept {
  const V::F u = V::load(up + j), m = V::load(mid + j), n = V::load(dn + j);
  s = central ? m : (u + n) + (m + m);
  d = n - u;
}

// gx and gy of kLanes vectors from s and d of those vectors and the one on each side
// (s[0], s[kLanes + 1]).
template <int64_t kLanes>
LOL_ALWAYS_INLINE void horizontal_in_registers(const V::F* s, const V::F* d, bool central, V::F* gx,
                                               V::F* gy) noexcept {
  const V::F half = V::set(0.5f);
  for (int64_t u = 0; u < kLanes; ++u) {
    const V::F s_left = lanes_shifted_right(s[u + 1], s[u]);
    const V::F s_right = lanes_shifted_left(s[u + 1], s[u + 2]);
    const V::F d_left = lanes_shifted_right(d[u + 1], d[u]);
    const V::F d_right = lanes_shifted_left(d[u + 1], d[u + 2]);
    const V::F d_mid = d[u + 1];
    gx[u] = central ? (s_right - s_left) * half : s_right - s_left;
    gy[u] = central ? d_mid * half : (d_left + d_right) + (d_mid + d_mid);
  }
}

// E of a plane of rows of 64 (DIAMOND's frames), two rows at a time: the same operations on each
// row as edges_plane_in_registers, the rows' eight square roots issued together and the loads
// they share made once. Rows i and i + 1 are contiguous, so their outputs are columns 0 .. 127
// from row i's start. A row of four vectors alone paid about 5 cycles of its own (lol_edges: 2.6
// ns per vector at 64 wide, 2.2 at 256). On the Zen 5 machine the loss at (32, 3, 64, 64) took
// 0.93-0.97x at r = 4 (four comparisons), 0.93-0.99x at r = 1, 0.94-0.95x at r = 8, 0.98x on
// noise, 0.97x on two threads. Returns the rows done: an odd last row is left to the caller.
inline int64_t edges_row_pairs_of_64(const EdgeParams& p, const float* x, int64_t h, float* e,
                                     float* gxq, float* gyq) noexcept {
  using F = V::F;
  constexpr int64_t w = 4 * V::width;
  const bool central = p.central;
  for (int64_t i = 0; i + 1 < h; i += 2) {
    const float* rows[4] = {x + max_i64(i - 1, 0) * w, x + i * w, x + (i + 1) * w,
                            x + min_i64(i + 2, h - 1) * w};
    F gx[8], gy[8];
    for (int64_t k = 0; k < 2; ++k) {
      F s[6], d[6];  // vectors -1 .. 4 of row i + k; columns -1 and 64 replicate 0 and 63
      for (int64_t v = 0; v < 4; ++v)
        vertical_in_registers(rows[k], rows[k + 1], rows[k + 2], v * V::width, central, s[v + 1],
                              d[v + 1]);
      s[0] = first_lane_everywhere(s[1]);
      d[0] = first_lane_everywhere(d[1]);
      s[5] = last_lane_everywhere(s[4]);
      d[5] = last_lane_everywhere(d[4]);
      horizontal_in_registers<4>(s, d, central, gx + 4 * k, gy + 4 * k);
    }
    edges_finish<V, 8>(p, gx, gy, e + i * w, gxq ? gxq + i * w : nullptr,
                       gyq ? gyq + i * w : nullptr, 0,
                       [](float* at, F v) LOL_INLINE_LAMBDA { V::store(at, v); });
  }
  return h - h % 2;
}

// E of a plane, a row at a time (see above).
template <bool kTail>
void edges_plane_in_registers(const EdgeParams& p, const float* x, int64_t h, int64_t w, float* e,
                              float* gxq, float* gyq) noexcept {
  using F = V::F;
  const bool central = p.central;
  // The last vector holds `tail` columns (1 .. 16): loaded and stored under a mask, its lanes
  // beyond the row made copies of column w - 1 (the replicated end).
  const int64_t vectors = (w + V::width - 1) / V::width;
  const int64_t tail = w - (vectors - 1) * V::width;
  const int64_t whole = kTail ? vectors - 1 : vectors;  // vectors of 16 columns
  const __mmask16 tail_lanes = static_cast<__mmask16>((1u << tail) - 1u);
  const int64_t first_row =
      !kTail && w == 4 * V::width ? edges_row_pairs_of_64(p, x, h, e, gxq, gyq) : 0;
  for (int64_t i = first_row; i < h; ++i) {
    const float* up = x + max_i64(i - 1, 0) * w;
    const float* mid = x + i * w;
    const float* dn = x + min_i64(i + 1, h - 1) * w;
    float* e_row = e + i * w;
    float* gxq_row = gxq ? gxq + i * w : nullptr;
    float* gyq_row = gyq ? gyq + i * w : nullptr;
    auto vertical = [&](int64_t v, F& s, F& d) {
      const int64_t j = v * V::width;
      if (!kTail || v < whole) {
        vertical_in_registers(up, mid, dn, j, central, s, d);
        return;
      }
      const F u = _mm512_maskz_loadu_ps(tail_lanes, up + j);
      const F m = _mm512_maskz_loadu_ps(tail_lanes, mid + j);
      const F n = _mm512_maskz_loadu_ps(tail_lanes, dn + j);
      const F s_row = central ? m : (u + n) + (m + m), d_row = n - u;
      const __m512i last = _mm512_set1_epi32(static_cast<int32_t>(tail - 1));
      s = _mm512_mask_blend_ps(tail_lanes, _mm512_permutexvar_ps(last, s_row), s_row);
      d = _mm512_mask_blend_ps(tail_lanes, _mm512_permutexvar_ps(last, d_row), d_row);
    };
    // s and d of the vectors before and at the group's first; column -1 replicates column 0.
    F s_before, d_before, s_first, d_first;
    vertical(0, s_first, d_first);
    s_before = first_lane_everywhere(s_first);
    d_before = first_lane_everywhere(d_first);
    auto group = [&](int64_t v0, auto lanes, bool in_tail) LOL_INLINE_LAMBDA {
      constexpr int64_t kLanes = decltype(lanes)::value;
      F s[kLanes + 2], d[kLanes + 2];  // vectors v0 - 1 .. v0 + kLanes
      s[0] = s_before;
      d[0] = d_before;
      s[1] = s_first;
      d[1] = d_first;
      for (int64_t u = 2; u < kLanes + 2; ++u) {
        if (v0 + u - 1 < vectors) {
          vertical(v0 + u - 1, s[u], d[u]);
        } else {  // column w replicates column w - 1
          s[u] = last_lane_everywhere(s[u - 1]);
          d[u] = last_lane_everywhere(d[u - 1]);
        }
      }
      F gx[kLanes], gy[kLanes];
      horizontal_in_registers<kLanes>(s, d, central, gx, gy);
      edges_finish<V, kLanes>(p, gx, gy, e_row, gxq_row, gyq_row, v0 * V::width,
                              [&](float* at, F v) LOL_INLINE_LAMBDA {
                                if (kTail && in_tail) {
                                  _mm512_mask_storeu_ps(at, tail_lanes, v);
                                } else {
                                  V::store(at, v);
                                }
                              });
      s_before = s[kLanes];
      d_before = d[kLanes];
      s_first = s[kLanes + 1];
      d_first = d[kLanes + 1];
    };
    int64_t v0 = 0;
    for (; v0 + 4 <= whole; v0 += 4)
      group(v0, std::integral_constant<int64_t, 4>{}, false);
    for (; v0 < vectors; ++v0)
      group(v0, std::integral_constant<int64_t, 1>{}, v0 >= whole);
  }
}
#endif

inline void edges_plane(const EdgeParams& p, const float* x, int64_t h, int64_t w, float* e,
                        float* gxq, float* gyq, float* scratch) noexcept {
#ifdef LOL_TARGET_AVX512
  if (w % V::width == 0) {
    edges_plane_in_registers<false>(p, x, h, w, e, gxq, gyq);
  } else {
    edges_plane_in_registers<true>(p, x, h, w, e, gxq, gyq);
  }
  return;
#endif
  // Row i's s and d are made while row i - 1 is finished: the horizontal pass reads them at
  // offsets of -1 and +1 from where they were stored, and a load straddling two stores still in
  // flight cannot be forwarded (it waits for both to reach the cache). Two buffers each.
  float* s_rows[2] = {scratch, scratch + 2 * (w + 2)};  // s[1 + j]; s[0], s[w + 1] replicate
  float* d_rows[2] = {scratch + (w + 2), scratch + 3 * (w + 2)};  // d[1 + j]
  const bool central = p.central;
  auto vertical = [&](int64_t i) {
    const float* up = x + max_i64(i - 1, 0) * w;
    const float* mid = x + i * w;
    const float* dn = x + min_i64(i + 1, h - 1) * w;
    float* s = s_rows[i & 1];
    float* d = d_rows[i & 1];
    auto column = [&](auto ops, int64_t j, int64_t at) {
      using O = decltype(ops);
      const auto u = O::load(up + j), m = O::load(mid + j), n = O::load(dn + j);
      O::store(s + at, central ? m : (u + n) + (m + m));
      O::store(d + at, n - u);
    };
    for_each_lane_overlap(w, [&](auto ops, int64_t j) { column(ops, j, 1 + j); });
    // The replicated ends, made again from x rather than loaded back from the row just stored
    // (a load from inside a vector store still in flight waits for it to reach the cache).
    column(ScalarOps{}, 0, 0);
    column(ScalarOps{}, w - 1, w + 1);
  };
  vertical(0);
  for (int64_t i = 0; i < h; ++i) {
    if (i + 1 < h) vertical(i + 1);
    const float* s = s_rows[i & 1];
    const float* d = d_rows[i & 1];

    float* e_row = e + i * w;
    float* gxq_row = gxq ? gxq + i * w : nullptr;
    float* gyq_row = gyq ? gyq + i * w : nullptr;
    // Four vectors at a time, their square roots issued together: perf put half of E's samples on
    // the two operations waiting for each one's result, one vector at a time (lol_edges took
    // 0.83-0.93x, lol_edges_backward 0.87-0.89x, by median of side-by-side runs).
    for_each_lane_group_overlap(w, [&](auto ops, int64_t j0, auto lanes) {
      using O = decltype(ops);
      constexpr int64_t kLanes = decltype(lanes)::value;
      typename O::F gx[kLanes], gy[kLanes];
      const auto half = O::set(0.5f);
      for (int64_t u = 0; u < kLanes; ++u) {
        const int64_t j = j0 + u * O::width;
        const auto s_left = O::load(s + j), s_right = O::load(s + j + 2);
        const auto d_left = O::load(d + j), d_mid = O::load(d + j + 1),
                   d_right = O::load(d + j + 2);
        gx[u] = central ? (s_right - s_left) * half : s_right - s_left;
        gy[u] = central ? d_mid * half : (d_left + d_right) + (d_mid + d_mid);
      }
      edges_finish<O, kLanes>(p, gx, gy, e_row, gxq_row, gyq_row, j0,
                              [](float* at, typename O::F v)
                                  LOL_INLINE_LAMBDA { O::store(at, v); });
    });
  }
}

// grad = scale * (dE/dx)^T g. Pass 1 takes each row through the adjoint of the horizontal
// operators (as_: dL/ds, bd: dL/dd); pass 2 through the adjoint of the vertical ones. Pass 2's row
// i needs pass 1's rows i - 1 to i + 1, so pass 1 runs ahead into rings of four rows, which stay
// in L1 whatever the plane's size: a row ahead with the products' buffers, two when pass 1 runs in
// registers (its stores then have a row longer to drain before pass 2 loads them: the loss took
// about 0.98x on the Zen 5 machine; with the buffers two rows ahead took the AVX2 loss 1.04x). The
// adjoint of replicate padding folds what lands on a padded index back onto the border.
inline void edges_backward_plane(const EdgeParams& p, const float* g, const float* gxq,
                                 const float* gyq, int64_t h, int64_t w, float scale, float* grad,
                                 float* scratch) noexcept {
  float* as_rows[4] = {scratch, scratch + w, scratch + 2 * w, scratch + 3 * w};
  float* bd_rows[4] = {scratch + 4 * w, scratch + 5 * w, scratch + 6 * w, scratch + 7 * w};
  float* padded = scratch + 8 * w;
  // a[1 + j] = g * gxq and b[1 + j] = g * gyq, zero at both ends; three of each, made two rows
  // ahead: pass 1 reads them one float off from where they were stored, and a load straddling two
  // stores waits for both to reach the cache (as in edges_plane). Two rows ahead instead of one
  // gives those stores a row longer to drain: the loss took 0.95-1.00x (median 0.98 of six
  // comparisons; the same change measured slower in edges_plane, which stays one row ahead).
  float* a_rows[3] = {padded, padded + 2 * (w + 2), padded + 4 * (w + 2)};
  float* b_rows[3] = {padded + (w + 2), padded + 3 * (w + 2), padded + 5 * (w + 2)};
  float* zero = padded + 6 * (w + 2);  // w + 2 zeros: the rows outside the plane
  for (int64_t j = 0; j < w + 2; ++j)
    zero[j] = 0.0f;
  for (int64_t k = 0; k < 3; ++k)
    a_rows[k][0] = a_rows[k][w + 1] = b_rows[k][0] = b_rows[k][w + 1] = 0.0f;
  const bool central = p.central;
#ifdef LOL_TARGET_AVX512
  // Pass 1 in registers (see lanes_shifted_right), with zeros beyond both ends of the row; the
  // products' rows are not made.
  constexpr bool in_registers = true;
  auto horizontal_in_registers = [&](int64_t i, auto tail_tag, auto central_tag) {
    constexpr bool kTail = decltype(tail_tag)::value;
    constexpr bool kCentral = decltype(central_tag)::value;
    using F = V::F;
    const float* g_row = g + i * w;
    const float* gxq_row = gxq + i * w;
    const float* gyq_row = gyq + i * w;
    float* as_row = as_rows[i % 4];
    float* bd_row = bd_rows[i % 4];
    // The last vector's lanes beyond the row load as zeros (the products' padding) and are not
    // stored.
    const int64_t vectors = (w + V::width - 1) / V::width;
    const int64_t tail = w - (vectors - 1) * V::width;
    const int64_t whole = kTail ? vectors - 1 : vectors;
    const __mmask16 tail_lanes = static_cast<__mmask16>((1u << tail) - 1u);
    const __mmask16 last_lane = static_cast<__mmask16>(1u << (tail - 1));
    const F zeros = V::set(0.0f), half = V::set(0.5f);
    auto product = [&](const float* factor, int64_t v) {
      const int64_t j = v * V::width;
      if (!kTail || v < whole) return F(V::load(g_row + j) * V::load(factor + j));
      return F(F(_mm512_maskz_loadu_ps(tail_lanes, g_row + j)) *
               F(_mm512_maskz_loadu_ps(tail_lanes, factor + j)));
    };
    auto store = [&](float* row, int64_t v, F value) {
      if (!kTail || v < whole) {
        V::store(row + v * V::width, value);
      } else {
        _mm512_mask_storeu_ps(row + v * V::width, tail_lanes, value);
      }
    };
    // One lane of value plus addend, the others as they are.
    auto add_at = [](F value, __mmask16 lane, F addend) {
      return F(_mm512_mask_add_ps(value, lane, value, addend));
    };
    F a_before = zeros, b_before = zeros;
    F a_here = product(gxq_row, 0), b_here = product(gyq_row, 0);
    // Vector v of a row of row_vectors (count's value, or `vectors` when that is 0).
    auto step = [&](int64_t v, auto count) LOL_INLINE_LAMBDA {
      const int64_t row_vectors = decltype(count)::value > 0 ? decltype(count)::value : vectors;
      F a_after = zeros, b_after = zeros;
      if (v + 1 < row_vectors) {
        a_after = product(gxq_row, v + 1);
        b_after = product(gyq_row, v + 1);
      }
      const F a_left = lanes_shifted_right(a_here, a_before);
      const F a_right = lanes_shifted_left(a_here, a_after);
      const F b_left = lanes_shifted_right(b_here, b_before);
      const F b_right = lanes_shifted_left(b_here, b_after);
      F as = kCentral ? (a_left - a_right) * half : a_left - a_right;
      F bd = kCentral ? b_here * half : (b_left + b_right) + (b_here + b_here);
      // Padded columns -1 and w fold onto columns 0 and w - 1, in the lanes that hold them, in
      // the order the buffered pass folds them (column 0 first).
      if (v == 0) {
        as = add_at(as, 1, kCentral ? F((zeros - a_here) * half) : F(zeros - a_here));
        if (!kCentral) bd = add_at(bd, 1, b_here);
      }
      if (v + 1 == row_vectors) {
        as = add_at(as, last_lane, kCentral ? F(a_here * half) : a_here);
        if (!kCentral) bd = add_at(bd, last_lane, b_here);
      }
      store(as_row, v, as);
      store(bd_row, v, bd);
      a_before = a_here;
      b_before = b_here;
      a_here = a_after;
      b_here = b_after;
    };
    if (!kTail && vectors == 4) {
      // Rows of 64 (DIAMOND's frames) unrolled, each vector's place in the row known: the loss at
      // (32, 3, 64, 64) took 0.97-0.98x. (Rows of one to four vectors, tails included, unrolled
      // alike through a switch: 1.00x at 64.)
      constexpr std::integral_constant<int64_t, 4> four{};
      step(0, four);
      step(1, four);
      step(2, four);
      step(3, four);
      return;
    }
    for (int64_t v = 0; v < vectors; ++v)
      step(v, std::integral_constant<int64_t, 0>{});
  };
#else
  constexpr bool in_registers = false;
#endif
  auto products = [&](int64_t i) {
    if (in_registers) return;
    const float* g_row = g + i * w;
    const float* gxq_row = gxq + i * w;
    const float* gyq_row = gyq + i * w;
    float* a = a_rows[i % 3];
    float* b = b_rows[i % 3];
    for_each_lane_overlap(w, [&](auto ops, int64_t j) {
      using O = decltype(ops);
      const auto gv = O::load(g_row + j);
      O::store(a + 1 + j, gv * O::load(gxq_row + j));
      O::store(b + 1 + j, gv * O::load(gyq_row + j));
    });
  };
  // Pass 1 on row i: in registers, or from the products' buffers, those of row i + 2 made first
  // (row i's were made two rows before).
  auto horizontal = [&](int64_t i) {
#ifdef LOL_TARGET_AVX512
    if (in_registers) {
      auto with_tail = [&](auto central_tag) {
        if (w % V::width == 0) {
          horizontal_in_registers(i, std::false_type{}, central_tag);
        } else {
          horizontal_in_registers(i, std::true_type{}, central_tag);
        }
      };
      if (central) {
        with_tail(std::true_type{});
      } else {
        with_tail(std::false_type{});
      }
      return;
    }
#endif
    if (i + 2 < h) products(i + 2);
    const float* a = a_rows[i % 3];
    const float* b = b_rows[i % 3];
    float* as_row = as_rows[i % 4];
    float* bd_row = bd_rows[i % 4];
    // gx[j] = s[j+1] - s[j-1]  =>  dL/ds[k] = a[k-1] - a[k+1];  gy[j] = d[j-1] + 2d[j] + d[j+1].
    for_each_lane_overlap(w, [&](auto ops, int64_t j) {
      using O = decltype(ops);
      const auto a_left = O::load(a + j), a_right = O::load(a + j + 2);
      const auto b_left = O::load(b + j), b_mid = O::load(b + j + 1), b_right = O::load(b + j + 2);
      const auto half = O::set(0.5f);
      O::store(as_row + j, central ? (a_left - a_right) * half : a_left - a_right);
      O::store(bd_row + j, central ? b_mid * half : (b_left + b_right) + (b_mid + b_mid));
    });
    // Padded columns -1 and w fold onto columns 0 and w - 1.
    const float a_first = a[1], a_last = a[w], b_first = b[1], b_last = b[w];
    if (central) {
      as_row[0] = as_row[0] + (0.0f - a_first) * 0.5f;
      as_row[w - 1] = as_row[w - 1] + a_last * 0.5f;
    } else {
      as_row[0] = as_row[0] + (0.0f - a_first);
      as_row[w - 1] = as_row[w - 1] + a_last;
      bd_row[0] = bd_row[0] + b_first;
      bd_row[w - 1] = bd_row[w - 1] + b_last;
    }
  };

  // s[i] = x[i-1] + 2x[i] + x[i+1] (central: x[i]), d[i] = x[i+1] - x[i-1]  =>
  // dL/dx[k] = dL/ds[k-1] + 2 dL/ds[k] + dL/ds[k+1] + dL/dd[k-1] - dL/dd[k+1], then the padded
  // rows -1 and h fold onto rows 0 and h - 1: row -1 carries dL/ds[0] - dL/dd[0] (central:
  // -dL/dd[0]), row h carries dL/ds[h-1] + dL/dd[h-1] (central: dL/dd[h-1]).
  products(0);
  if (h > 1) products(1);
  const int64_t ahead = in_registers ? 2 : 1;  // rows pass 1 runs ahead of pass 2
  for (int64_t i = 0; i < ahead && i < h; ++i)
    horizontal(i);
  for (int64_t i = 0; i < h; ++i) {
    if (i + ahead < h) horizontal(i + ahead);
    const float* as_up = i > 0 ? as_rows[(i + 3) % 4] : zero;
    const float* as_mid = as_rows[i % 4];
    const float* as_dn = i + 1 < h ? as_rows[(i + 1) % 4] : zero;
    const float* bd_up = i > 0 ? bd_rows[(i + 3) % 4] : zero;
    const float* bd_mid = bd_rows[i % 4];
    const float* bd_dn = i + 1 < h ? bd_rows[(i + 1) % 4] : zero;
    const bool first = i == 0, last = i + 1 == h;
    float* out = grad + i * w;
    for_each_lane_overlap(w, [&](auto ops, int64_t j) {
      using O = decltype(ops);
      const auto su = O::load(as_up + j), sm = O::load(as_mid + j), sd = O::load(as_dn + j);
      const auto du = O::load(bd_up + j), dm = O::load(bd_mid + j), dd = O::load(bd_dn + j);
      auto total = central ? sm + (du - dd) : ((su + sd) + (sm + sm)) + (du - dd);
      if (first) total = total + (central ? O::set(0.0f) - dm : sm - dm);
      if (last) total = total + (central ? dm : sm + dm);
      O::store(out + j, total * O::set(scale));
    });
  }
}
