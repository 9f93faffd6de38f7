// Kernels of the grey-scale dilation Dilate_r (lol/dilate.hpp). Included by target_impl.inl
// inside a per-target namespace.
//
// The square window is separable: a horizontal pass (row maxima) then a vertical pass (maxima of
// those over rows). Taking the first row that reaches the maximum, and within it the first
// column, gives the lexicographically smallest (row, column) of the 2-D window: the tie rule.
// Each pass scans the window directly for small r (direct_max_radius()), and otherwise uses van
// Herk / Gil-Werman: blocks of k = 2r + 1 with a running maximum forward (g) and backward (h), so
// any clipped window [a, b] is max(h[a], g[b]) and the cost does not depend on r. Van Herk runs
// vectorised along rows; the row pass does it on the transposed plane.
//
// Comparisons are strict (v > best) going forward and non-strict (v >= best) going backward, so
// that among equal values the smallest index wins.

constexpr float kMinusInf = -__builtin_inff();

// Rows here are short (a 64-wide plane is 4 AVX-512 vectors): a vector loop beats a memcpy call.
inline void copy_floats(const float* from, int64_t count, float* to) noexcept {
  for_each_lane_overlap(count, [&](auto ops, int64_t j) {
    using O = decltype(ops);
    O::store(to + j, O::load(from + j));
  });
}
inline void fill_floats(float value, int64_t count, float* to) noexcept {
  for_each_lane_overlap(
      count, [&](auto ops, int64_t j) { decltype(ops)::store(to + j, decltype(ops)::set(value)); });
}

// The longest window any scan unrolls: a direct scan's 2r + 1 (r up to the largest
// direct_max_radius()), or the backward's gathers: 2r + 1 along rows, and 2r + 4 rows for the
// column stage's four outputs, r <= kGatherMaxRadius.
constexpr int64_t kMaxTaps =
    std::max({2 * kDirectMaxRadiusIndexed + 1, 2 * kDirectMaxRadiusIndexedHuge + 1,
              2 * kDirectMaxRadiusColumns + 1, 2 * kDirectMaxRadiusValues + 1,
              2 * kDirectMaxRadiusValuesWide + 1, 2 * kDirectMaxRadiusValuesHuge + 1,
              2 * kGatherMaxRadius + 4});
static_assert(kMaxTaps <= 2 * kDirectMaxRadius + 1,
              "the scans' pads are sized by kDirectMaxRadius");

// Calls body(std::integral_constant<int64_t, N>{}) with N = n, 1 <= n <= kMaxTaps: the window
// scans get a compile-time length, so that they unroll into straight-line code the CPU can
// overlap across pixels. Only the lengths in use are instantiated (each is a copy of the scan,
// forced inline); a longer one would be a bug, and traps.
template <int64_t N = 1, class Body>
LOL_ALWAYS_INLINE void with_taps(int64_t n, Body&& body) noexcept {
  if constexpr (N <= kMaxTaps) {
    if (n == N) return body(std::integral_constant<int64_t, N>{});
    with_taps<N + 1>(n, body);
  } else {
    __builtin_trap();
  }
}

// Arg-max columns are tracked as floats in the vectorised row pass: exact below 2^24.
constexpr int64_t kFloatIndexLimit = int64_t{1} << 24;

// out[j] = the maximum of tap(k)[j] over the window's kTaps taps, k ascending, for j in [0, w):
// O::max(v, best) is v > best ? v : best, so the earliest tap wins ties. Four vectors side by side,
// so that their chains over the taps overlap. The direct scans of both passes, without indices.
template <int64_t kTaps, class Tap>
LOL_ALWAYS_INLINE void window_max(Tap tap, int64_t w, float* out) noexcept {
  for_each_lane_group_overlap(w, [&](auto ops, int64_t j, auto lanes) LOL_INLINE_LAMBDA {
    using O = decltype(ops);
    constexpr int64_t kLanes = decltype(lanes)::value;
    typename O::F best[kLanes];
    for (int64_t u = 0; u < kLanes; ++u)
      best[u] = O::load(tap(0) + j + u * O::width);
    for (int64_t k = 1; k < kTaps; ++k) {
      for (int64_t u = 0; u < kLanes; ++u)
        best[u] = O::max(O::load(tap(k) + j + u * O::width), best[u]);
    }
    for (int64_t u = 0; u < kLanes; ++u)
      O::store(out + j + u * O::width, best[u]);
  });
}

// Four outputs at once of the column pass's direct scan: out_k (k = 0 .. 3) = the maximum of
// at(k) .. at(k + kTaps - 1), in the window's order, handed to store(k, out_k). The four windows
// share their middle rows C = at(3) .. at(kTaps - 1): out_k = max(L_k, C, R_k), L_k the rows before
// C (at(k) .. at(2)), R_k those after (at(kTaps) .. at(kTaps - 1 + k)), each a running maximum. Per
// output, about kTaps / 2 max and 3 loads instead of kTaps - 1 and kTaps. later(a, b) takes b,
// which covers later rows, only when it is greater: among equal values the earliest row wins, the
// direct scan's tie rule, with the same bits.
template <int64_t kTaps, class At, class Later, class Store>
LOL_ALWAYS_INLINE void four_windows(At at, Later later, Store store) noexcept {
  if constexpr (kTaps < 3) {  // instantiated by with_taps, never called: r >= 1
    __builtin_trap();
  } else {
    const auto l2 = at(2);
    const auto l1 = later(at(1), l2);
    const auto l0 = later(at(0), l1);
    const auto r1 = at(kTaps);
    const auto r2 = later(r1, at(kTaps + 1));
    const auto r3 = later(r2, at(kTaps + 2));
    if constexpr (kTaps == 3) {  // no middle rows
      store(0, l0);
      store(1, later(l1, r1));
      store(2, later(l2, r2));
      store(3, r3);
    } else {
      auto c = at(3);
      for (int64_t k = 4; k < kTaps; ++k)
        c = later(c, at(k));
      store(0, later(l0, c));
      store(1, later(later(l1, c), r1));
      store(2, later(later(l2, c), r2));
      store(3, later(c, r3));
    }
  }
}

// four_windows without indices: out rows out_stride apart.
template <int64_t kTaps, class Row>
LOL_ALWAYS_INLINE void window_max_four(Row row, int64_t w, float* out,
                                       int64_t out_stride) noexcept {
  for_each_lane_overlap(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
    using O = decltype(ops);
    four_windows<kTaps>([&](int64_t k) LOL_INLINE_LAMBDA { return O::load(row(k) + j); },
                        [](typename O::F a, typename O::F b)
                            LOL_INLINE_LAMBDA { return O::max(b, a); },
                        [&](int64_t k, typename O::F v)
                            LOL_INLINE_LAMBDA { O::store(out + k * out_stride + j, v); });
  });
}

// four_windows with the arg-max rows, for rows first_row + k < kFloatIndexLimit: each value
// carries its row's offset k as a float, and the stored index is first_row + k.
template <int64_t kTaps, class Row>
LOL_ALWAYS_INLINE void window_max_four_indexed(Row row, int64_t first_row, int64_t w, float* out,
                                               float* argrow, int64_t out_stride) noexcept {
  for_each_lane_overlap(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
    using O = decltype(ops);
    struct Best {
      typename O::F value, offset;
    };
    const auto base = O::set(static_cast<float>(first_row));
    four_windows<kTaps>(
        [&](int64_t k) LOL_INLINE_LAMBDA {
          return Best{O::load(row(k) + j), O::set(static_cast<float>(k))};
        },
        [](const Best& a, const Best& b) LOL_INLINE_LAMBDA {
          // O::max(b, a) is select(b > a, b, a) bit for bit, and need not wait for the compare
          // (likewise in dilate_columns_direct's other scans and the row pass in registers): the
          // loss at (32, 3, 64, 64), r = 4, took 0.965-0.989x on the Zen 5 machine (six
          // comparisons), 0.98x on noise. van Herk's chains so gained nothing (1.00x).
          const auto greater = b.value > a.value;
          return Best{O::max(b.value, a.value), O::select(greater, b.offset, a.offset)};
        },
        [&](int64_t k, const Best& v) LOL_INLINE_LAMBDA {
          O::store(out + k * out_stride + j, v.value);
          O::store(argrow + k * out_stride + j, O::to_index_bits(v.offset + base));
        });
  });
}

// Row i of the direct row scan without indices, on a plane of h rows of w:
// out[j] = max row[max(0, j-r) .. min(w-1, j+r)], kTaps = 2r + 1.
//
// On rows with a row above and below (so that reading r floats beyond either end stays inside
// the plane) the taps are loaded straight from the row, and in the vectors at the two ends the
// lanes beyond the row are set to -inf. Other rows are copied into pad (w + 2r floats, -inf
// beyond the row's ends) first. Either way the same taps in the same order: the same bits.
// Copying every row cost each vector a load and a store more: without it lol_dilate took
// 0.79-0.89x at N = 64 and 256 and 0.72-0.79x at N = 1024 (r = 1, 2, 4 where direct), the loss
// 0.97-0.99x. Copying just the ends into pad cost more than it saved (1.16-1.31x at N = 64), and
// the indexed scan's loads straight from the row made the loss slower (below).
template <int64_t kTaps>
LOL_ALWAYS_INLINE void row_max_values(const float* a, int64_t h, int64_t w, int64_t i, float* out,
                                      float* pad) noexcept {
  constexpr int64_t r = (kTaps - 1) / 2;
  const float* row = a + i * w;
  if constexpr (V::width > 1) {
    constexpr int64_t e = (r + V::width - 1) / V::width * V::width;  // outputs at each end
    if (i > 0 && i + 1 < h && w >= 2 * e && w < kFloatIndexLimit) {
      using O = V;
      const auto width = O::set(static_cast<float>(w));
      auto tap = [&](int64_t first) LOL_INLINE_LAMBDA {
        const auto v = O::load(row + first);
        if (first >= 0 && first + O::width <= w) return v;
        const auto lane = O::iota() + O::set(static_cast<float>(first));
        return O::select(O::both(lane >= O::set(0.0f), lane < width), v, O::set(kMinusInf));
      };
      auto edge_vector = [&](int64_t j) LOL_INLINE_LAMBDA {
        auto best = tap(j - r);
        for (int64_t k = 1; k < kTaps; ++k)
          best = O::max(tap(j + k - r), best);
        O::store(out + j, best);
      };
      for (int64_t j = 0; j < e; j += O::width)
        edge_vector(j);
      window_max<kTaps>([row](int64_t k) LOL_INLINE_LAMBDA { return row + e - r + k; }, w - 2 * e,
                        out + e);
      for (int64_t j = w - e; j < w; j += O::width)
        edge_vector(j);
      return;
    }
  }
  copy_floats(row, w, pad + r);
  window_max<kTaps>([pad](int64_t k) LOL_INLINE_LAMBDA { return pad + k; }, w, out);
}

// Row pass, direct, over the h rows of a: t[i][j] = max a[i][max(0, j-r) .. min(w-1, j+r)],
// 1 <= r <= kDirectMaxRadius. pad holds w + 2r floats (with indices, two of them), -inf beyond
// the row's ends. O::max(v, best) is v > best ? v : best: the earlier column wins ties. The
// window's length is dispatched once per plane, not per row.
inline void dilate_rows_direct(const float* a, int64_t h, int64_t w, int64_t r, float* t,
                               float* argcol_plane, float* pad) noexcept {
  fill_floats(kMinusInf, r, pad);
  fill_floats(kMinusInf, r, pad + r + w);
  const int64_t span = 2 * r;
  if (!argcol_plane) {
    with_taps(span + 1, [&](auto taps) LOL_INLINE_LAMBDA {
      for (int64_t i = 0; i < h; ++i)
        row_max_values<decltype(taps)::value>(a, h, w, i, t + i * w, pad);
    });
    return;
  }
  if (w > kFloatIndexLimit) {
    // Too wide for float columns: the same scan on integers, one pixel at a time.
    for (int64_t i = 0; i < h; ++i) {
      copy_floats(a + i * w, w, pad + r);
      float* out = t + i * w;
      float* argcol = argcol_plane + i * w;
      for (int64_t j = 0; j < w; ++j) {
        float best = pad[j];
        int64_t col = j - r;
        for (int64_t k = 1; k <= span; ++k) {
          if (pad[j + k] > best) {
            best = pad[j + k];
            col = j - r + k;
          }
        }
        out[j] = best;
        argcol[j] = index_bits(max_i64(col, 0));
      }
    }
    return;
  }
  // With indices, row i + 1 is copied into a second pad while row i is scanned: the scan's loads
  // straddle the copy's stores, which cannot be forwarded while in flight. (Measured: this pays
  // with indices, and costs without them. Taking the taps straight from the row, as
  // row_max_values does, made the loss 1.09-1.14x at r = 1 and 2.)
  float* pads[2] = {pad, pad + w + 2 * r};
  fill_floats(kMinusInf, r, pads[1]);
  fill_floats(kMinusInf, r, pads[1] + r + w);
  copy_floats(a, w, pads[0] + r);
  with_taps(span + 1, [&](auto taps) LOL_INLINE_LAMBDA {
    for (int64_t i = 0; i < h; ++i) {
      if (i + 1 < h) copy_floats(a + (i + 1) * w, w, pads[(i + 1) & 1] + r);
      const float* row_pad = pads[i & 1];
      float* out = t + i * w;
      float* argcol = argcol_plane + i * w;
      for_each_lane_group_overlap(w, [&](auto ops, int64_t j, auto lanes) LOL_INLINE_LAMBDA {
        using O = decltype(ops);
        constexpr int64_t kLanes = decltype(lanes)::value;
        typename O::F best[kLanes], offset[kLanes];
        for (int64_t u = 0; u < kLanes; ++u) {
          best[u] = O::load(row_pad + j + u * O::width);
          offset[u] = O::set(0.0f);
        }
        for (int64_t k = 1; k < decltype(taps)::value; ++k) {
          for (int64_t u = 0; u < kLanes; ++u) {
            const auto v = O::load(row_pad + j + u * O::width + k);
            const auto greater = v > best[u];
            best[u] = O::select(greater, v, best[u]);
            offset[u] = O::select(greater, O::set(static_cast<float>(k)), offset[u]);
          }
        }
        for (int64_t u = 0; u < kLanes; ++u) {
          const int64_t c = j + u * O::width;
          O::store(out + c, best[u]);
          // Only the left padding can win a tie (with -inf values): clamp it to column 0.
          const auto first = O::iota() + O::set(static_cast<float>(c - r));
          auto column = offset[u] + first;
          if (c < r) column = O::max(column, O::set(0.0f));
          O::store(argcol + c, O::to_index_bits(column));
        }
      });
    }
  });
}

#ifdef LOL_TARGET_AVX512
// The first maximum of two ranges in order, lane by lane: `later` only where strictly greater
// (maxps returns its second operand on ties), so that +0 and -0 keep the direct scan's tie rule.
LOL_ALWAYS_INLINE __m512 join_in_order(__m512 earlier, __m512 later) noexcept {
  return _mm512_max_ps(later, earlier);
}

// The row pass in registers (AVX-512), 1 <= r <= kInRegistersMaxRadius: each row's vectors are
// loaded once, and a window's taps come from the lanes of the vectors beside it by valignd,
// without van Herk's transposes or the direct scan's reloads. Windows double: m_1 = a, and
// m_2s[j] = m_s[j] (+) m_s[j + s] covers [j, j + 2s - 1]; with P the largest power of two up to
// 2r + 1, the window [j - r, j + r] is m_P[j - r] (+) m_P[j + r - P + 1], two ranges that overlap.
// (+) keeps its left operand (the earlier range) unless the right one is strictly greater, so the
// result is the first maximum of the union, overlapping or not: the direct scan's value and
// column, the same bits (no NaN: the loss checks, and NaN has no first maximum).
//
// A row goes kRowChunk output vectors at a time, with the vector before and the one after them:
// m_P of a vector needs the first lanes of the next one's m_s (which its own lanes give), and the
// window's left range starts in the vector before. Lanes beyond the row are -inf; columns before
// it (where a -inf window's first maximum lies) are clamped to 0, as the padded scan does.
constexpr int64_t kRowChunk = 4;

// Output vectors c0 .. c0 + kN - 1 of a row of `vectors` vectors (the last one has tail_lanes),
// with vector c0 - 1 before them and, when kRightReal, vector c0 + kN after them (else they end
// the row). offset: each range's first maximum, from the range's start, as an int32 lane: its
// additions, and the column's clamp at the end, are then integer operations, which run on all
// four vector pipes of the Zen 5 machine, where the float compares, adds and max share two (the
// indexed row pass, timed alone inside the loss at (32, 3, 64, 64), r = 4, took 0.93x; the same
// bits).
template <int64_t kRadius, bool kIndexed, int64_t kN, bool kRightReal>
LOL_ALWAYS_INLINE void row_chunk_in_registers(const float* row, int64_t c0, int64_t vectors,
                                              __mmask16 tail_lanes, float* out,
                                              float* col_out) noexcept {
  using F = __m512;
  constexpr int64_t kTaps = 2 * kRadius + 1;
  constexpr int64_t kPower = kTaps >= 16 ? 16 : kTaps >= 8 ? 8 : kTaps >= 4 ? 4 : 2;
  constexpr int64_t kRightStart = kPower - 1 - kRadius;    // the right range starts at j - this
  constexpr int64_t kHave = kRightReal ? kN + 2 : kN + 1;  // vectors held: c0 - 1 .. c0 + kN (- 1)
  const F minus_inf = _mm512_set1_ps(kMinusInf);
  const F zero = _mm512_setzero_ps();
  auto mask_of = [&](int64_t v) LOL_INLINE_LAMBDA {
    return v == vectors - 1 ? tail_lanes : static_cast<__mmask16>(0xffff);
  };
  F m[kHave];
  __m512i offset[kIndexed ? kHave : 1];
  m[0] = c0 > 0 ? _mm512_loadu_ps(row + (c0 - 1) * V::width) : minus_inf;
  for (int64_t k = 1; k < kHave; ++k) {
    const int64_t v = c0 + k - 1;
    const bool last_of_row = !kRightReal && k == kN;
    m[k] = last_of_row   ? load_lanes(minus_inf, tail_lanes, row + v * V::width)
           : k == kN + 1 ? load_lanes(minus_inf, mask_of(v), row + v * V::width)
                         : _mm512_loadu_ps(row + v * V::width);
  }
  const __m512i no_offset = _mm512_setzero_si512();
  // Each lane's window starts at column c0 * 16 - r + lane (before the row near its start).
  const __m512i first_column = _mm512_add_epi32(
      lane_indices(), _mm512_set1_epi32(static_cast<int32_t>(c0 * V::width - kRadius)));
  // The column of output vector k's window's first maximum, offset `off` into it, clamped to 0.
  auto column_of = [&](int64_t k, __m512i off) LOL_INLINE_LAMBDA {
    const __m512i column = _mm512_add_epi32(
        off, _mm512_add_epi32(first_column,
                              _mm512_set1_epi32(static_cast<int32_t>((k - 1) * V::width))));
    return _mm512_castsi512_ps(_mm512_max_epi32(column, _mm512_setzero_si512()));  // column 0 up
  };
  // Every value of the windows +0 (E's flat parts): each window's first element, +0, and its
  // column, j - r clamped to 0, without the doubling. The lanes filled with -inf are left out.
  if constexpr (kIndexed) {
    __m512i bits = c0 > 0 ? _mm512_castps_si512(m[0]) : _mm512_setzero_si512();
    for (int64_t k = 1; k < kHave; ++k) {
      const __mmask16 real = !kRightReal && k == kN ? tail_lanes
                             : k == kN + 1          ? mask_of(c0 + kN)
                                                    : static_cast<__mmask16>(0xffff);
      bits = _mm512_or_si512(bits, _mm512_maskz_mov_epi32(real, _mm512_castps_si512(m[k])));
    }
    if (_mm512_test_epi32_mask(bits, bits) == 0) {
      for (int64_t k = 1; k <= kN; ++k) {
        const int64_t v = c0 + k - 1;
        const __mmask16 lanes =
            !kRightReal && k == kN ? tail_lanes : static_cast<__mmask16>(0xffff);
        store_lanes(col_out + v * V::width, lanes, column_of(k, no_offset));
        store_lanes(out + v * V::width, lanes, zero);
      }
      return;
    }
    for (int64_t k = 0; k < kHave; ++k)
      offset[k] = no_offset;
  }
  // The right candidate wins only when strictly greater; its offset is its own plus `distance`.
  auto combine = [&](F& value, __m512i& off, F right_value, __m512i right_off,
                     int32_t distance) LOL_INLINE_LAMBDA {
    if constexpr (kIndexed) {
      const __mmask16 greater = _mm512_cmp_ps_mask(right_value, value, _CMP_GT_OQ);
      off = _mm512_mask_add_epi32(off, greater, right_off, _mm512_set1_epi32(distance));
      value = join_in_order(value, right_value);  // the blend by greater (window_max_four_indexed)
    } else {
      value = join_in_order(value, right_value);
      (void)off, (void)right_off, (void)distance;
    }
  };
  auto level = [&](auto shift) LOL_INLINE_LAMBDA {
    constexpr int64_t kShift = decltype(shift)::value;
    // Ascending and in place: vector k reads vector k + 1's m_s before it becomes m_2s. The
    // vector after the last held is -inf (beyond the row), or its lanes are not used.
    for (int64_t k = 0; k < kHave; ++k) {
      const F next = k + 1 < kHave ? m[k + 1 < kHave ? k + 1 : k] : minus_inf;
      const F right = lanes_ahead<kShift>(m[k], next);
      if constexpr (kIndexed) {
        const __m512i next_off = k + 1 < kHave ? offset[k + 1 < kHave ? k + 1 : k] : no_offset;
        combine(m[k], offset[k], right, lanes_ahead<kShift>(offset[k], next_off),
                static_cast<int32_t>(kShift));
      } else {
        __m512i unused = no_offset;
        combine(m[k], unused, right, unused, 0);
      }
    }
  };
  level(std::integral_constant<int64_t, 1>{});
  if constexpr (kPower >= 4) level(std::integral_constant<int64_t, 2>{});
  if constexpr (kPower >= 8) level(std::integral_constant<int64_t, 4>{});
  if constexpr (kPower >= 16) level(std::integral_constant<int64_t, 8>{});
  for (int64_t k = 1; k <= kN; ++k) {
    const int64_t v = c0 + k - 1;
    const __mmask16 lanes = !kRightReal && k == kN ? tail_lanes : static_cast<__mmask16>(0xffff);
    F value = lanes_ahead<V::width - kRadius>(m[k - 1], m[k]);
    const F right = lanes_ahead<V::width - kRightStart>(m[k - 1], m[k]);
    if constexpr (kIndexed) {
      __m512i off = lanes_ahead<V::width - kRadius>(offset[k - 1], offset[k]);
      combine(value, off, right, lanes_ahead<V::width - kRightStart>(offset[k - 1], offset[k]),
              static_cast<int32_t>(kRadius - kRightStart));
      store_lanes(col_out + v * V::width, lanes, column_of(k, off));
    } else {
      __m512i unused = no_offset;
      combine(value, unused, right, unused, 0);
    }
    store_lanes(out + v * V::width, lanes, value);
  }
}

template <int64_t kRadius, bool kIndexed>
void dilate_rows_in_registers(const float* a, int64_t h, int64_t w, float* t, int64_t t_stride,
                              float* argcol) noexcept {
  static_assert(kRadius >= 1 && kRadius <= 15, "windows of 3 .. 31 taps");
  const int64_t vectors = (w + V::width - 1) / V::width;
  const int64_t tail = w - (vectors - 1) * V::width;  // 1 .. 16 columns in the last vector
  const __mmask16 tail_lanes = static_cast<__mmask16>((1u << tail) - 1u);
  int64_t first_row = 0;
  if (vectors == kRowChunk) {
    // Rows of one chunk (49 to 64 wide; DIAMOND's frames are 64) two at a time, without the
    // dispatch on the last chunk's size: the loss at (32, 3, 64, 64) took 0.97-1.03x at r = 4
    // (median 0.985 of eight comparisons), 0.96-0.99x at r = 1, 0.99x at r = 8.
    for (; first_row + 1 < h; first_row += 2) {
      for (int64_t k = 0; k < 2; ++k) {
        const int64_t i = first_row + k;
        row_chunk_in_registers<kRadius, kIndexed, kRowChunk, false>(
            a + i * w, 0, vectors, tail_lanes, t + i * t_stride,
            kIndexed ? argcol + i * w : nullptr);
      }
    }
  }
  for (int64_t i = first_row; i < h; ++i) {
    const float* row = a + i * w;
    float* out = t + i * t_stride;
    float* col_out = kIndexed ? argcol + i * w : nullptr;
    int64_t c0 = 0;
    for (; c0 + kRowChunk < vectors; c0 += kRowChunk) {
      row_chunk_in_registers<kRadius, kIndexed, kRowChunk, true>(row, c0, vectors, tail_lanes, out,
                                                                 col_out);
    }
    auto last = [&](auto n) LOL_INLINE_LAMBDA {
      row_chunk_in_registers<kRadius, kIndexed, decltype(n)::value, false>(
          row, c0, vectors, tail_lanes, out, col_out);
    };
    static_assert(kRowChunk == 4, "the last chunk's sizes below");
    switch (vectors - c0) {
      case 1:
        last(std::integral_constant<int64_t, 1>{});
        break;
      case 2:
        last(std::integral_constant<int64_t, 2>{});
        break;
      case 3:
        last(std::integral_constant<int64_t, 3>{});
        break;
      default:
        last(std::integral_constant<int64_t, 4>{});
        break;
    }
  }
}

// How many steps after vector k of a row comes in dilate_rows_streaming makes output k (its kLag,
// below): with P the largest power of two up to 2r + 1, m_P of vector t - 5 (P = 32) or t - 7
// (P = 64) is made at step t, and output k needs it up to vector k - (P - 1 - r) / 16; for r a
// multiple of 16, m_R of vector k + r / 16 - R / 16, made at step k + r / 16 + 3. A row streams
// when it has more vectors than that.
constexpr int64_t streaming_lag(int64_t r) noexcept {
  const int64_t power = 2 * r + 1 >= 64 ? 64 : 32;
  if (r % V::width == 0) return r / V::width + 3;
  return (power == 64 ? 7 : 5) - (power - 1 - r) / V::width;
}

// The row pass in registers without indices for kInRegistersMaxRadius < r <= kStreamingMaxRadius
// (windows of 33 to 127 taps): the same doubling, streamed along the row a vector at a time.
// Iteration t loads vector t (-inf beyond the row) and takes each doubling a step further on the
// vectors before it: m_2 of t - 1, m_4 of t - 2, m_8 of t - 3, m_16 of t - 4 (in-vector shifts),
// then m_32 of t - 5 = m_16 of t - 5 (+) m_16 of t - 4, and m_64 of t - 7 = m_32 of t - 7 (+)
// m_32 of t - 5 (whole vectors). Output vector k, once the m_P it takes are made, is
// m_P[j - r] (+) m_P[j + r - P + 1] from the last few m_P vectors. The plane's rows are one
// stream, each after ceil(r / 16) vectors of -inf (below). Every running value starts as -inf,
// which is what each of them holds before the first row (their ranges end before column 0 at
// t = 0).
template <int64_t kRadius>
void dilate_rows_streaming(const float* a, int64_t h, int64_t w, float* t_out, int64_t t_stride,
                           bool m4_from_loads) noexcept {
  using F = __m512;
  constexpr int64_t kTaps = 2 * kRadius + 1;
  static_assert(kTaps >= 32 && kTaps < 128, "windows of 33 .. 127 taps");
  constexpr int64_t kPower = kTaps >= 64 ? 64 : 32;
  constexpr int64_t kDepth = kPower == 64 ? 7 : 5;  // m_P of vector t - kDepth is made at t
  constexpr int64_t kRightStart = kPower - 1 - kRadius;
  constexpr int64_t kLeftVectors = kRadius / V::width, kLeftLanes = kRadius % V::width;
  constexpr int64_t kRightVectors = kRightStart / V::width, kRightLanes = kRightStart % V::width;
  static_assert(kRightVectors <= kLeftVectors, "the right range starts no earlier");
  // r a multiple of 16 (16, 32, 48; q = r / 16): the window [j - r, j + r] is ranges of R taps
  // that start on whole vectors, m_R of vectors k - q, k - q + R / 16, .., k + q - R / 16 (R = 16
  // for q = 1, else 32), then column j + r alone, lane for lane vector k + q of the row: no m_64,
  // no shift for the output, and one step fewer per row. Vector k + q is taken from the registers
  // (stop 44 loaded it again, a fifth load a step, and the pass took 1.05-1.16x).
  constexpr bool kWhole = kLeftLanes == 0;
  constexpr int64_t kRangeVectors = kLeftVectors == 1 ? 1 : 2;  // R / 16
  // Output k takes m_P of vectors k - kLeftVectors - 1 .. k - kRightVectors: it is made at step
  // k + kLag, as soon as the last of those is (r = 32 .. 47: a step sooner than m_P of k itself,
  // so a row takes one step fewer). Whole: m_R of k + q - R / 16, made at step k + q + 3, and
  // vector k + q of the row, three steps old by then.
  constexpr int64_t kLag = streaming_lag(kRadius);
  static_assert(kLag == (kWhole ? kLeftVectors + 3 : kDepth - kRightVectors), "as above");
  // Whole: m_R of k - q .. k + q - R / 16.
  constexpr int64_t kRing =
      kWhole ? 2 * kLeftVectors - kRangeVectors + 1 : kLeftVectors + 2 - kRightVectors;
  const int64_t vectors = (w + V::width - 1) / V::width;
  const int64_t tail = w - (vectors - 1) * V::width;
  const __mmask16 tail_lanes = static_cast<__mmask16>((1u << tail) - 1u);
  const F minus_inf = _mm512_set1_ps(kMinusInf);
  auto join = join_in_order;
  // Lanes from `back` vectors and `lanes` lanes before vector k's (ring[kRing - 1] is that of
  // k - kRightVectors).
  auto before = [](const F* ring, auto vectors_back, auto lanes_back) LOL_INLINE_LAMBDA {
    constexpr int64_t kBack = decltype(vectors_back)::value - kRightVectors;
    constexpr int64_t kLanes = decltype(lanes_back)::value;
    if constexpr (kLanes == 0) {
      return ring[kRing - 1 - kBack];
    } else {
      return lanes_ahead<V::width - kLanes>(ring[kRing - 2 - kBack], ring[kRing - 1 - kBack]);
    }
  };
  // One stream through the plane: each row comes after kGap vectors of -inf (r lanes or more, so
  // that no window reaches from one row into the next), and its last outputs are made while the
  // next row's first vectors come in, instead of a drain and a ramp-up of kLag steps per row (at
  // r = 32, 256 wide, 18 steps a row instead of 21).
  constexpr int64_t kGap = (kRadius + V::width - 1) / V::width;
  static_assert(kGap < kLag, "the row before's outputs are made during the next row's steps");
  F x_prev = minus_inf, m2_prev = minus_inf, m4_prev = minus_inf, m8_prev = minus_inf;
  // Whole: vectors t - 2 and t - 3 of the stream before step t, and t - 3 for its output.
  F x_back2 = minus_inf, x_back3 = minus_inf, x_right = minus_inf;
  F m16_prev = minus_inf, m32[2] = {minus_inf, minus_inf};  // m_32 of t - 6, t - 7
  F ring[kRing];
  for (int64_t r = 0; r < kRing; ++r)
    ring[r] = minus_inf;
  // The steps from m_4 of vector t - 2 on: m_8 of t - 3 .. m_P of t - kDepth, into the ring.
  auto step_from_m4 = [&](F m4) LOL_INLINE_LAMBDA {
    const F m8 = join(m4_prev, lanes_ahead<4>(m4_prev, m4));   // t - 3
    const F m16 = join(m8_prev, lanes_ahead<8>(m8_prev, m8));  // t - 4
    const F m32_now = join(m16_prev, m16);                     // t - 5
    m4_prev = m4, m8_prev = m8, m16_prev = m16;
    F made;  // m_P of vector t - kDepth (whole: m_R of t - 3 - R / 16)
    if constexpr (kWhole && kRangeVectors == 1) {
      made = m16;
    } else if constexpr (kPower == 32 || kWhole) {
      made = m32_now;
    } else {
      made = join(m32[1], m32_now);  // m_32 of t - 7 and of t - 5
      m32[1] = m32[0];
      m32[0] = m32_now;
    }
    for (int64_t r = 0; r + 1 < kRing; ++r)
      ring[r] = ring[r + 1];
    ring[kRing - 1] = made;
  };
  // Step t takes vector t of the stream in (x) and m_2 of t - 1 from x and the vector before.
  auto step = [&](F x) LOL_INLINE_LAMBDA {
    const F m2 = join(x_prev, lanes_ahead<1>(x_prev, x));     // vector t - 1
    const F m4 = join(m2_prev, lanes_ahead<2>(m2_prev, m2));  // t - 2
    if constexpr (kWhole) x_right = x_back3, x_back3 = x_back2, x_back2 = x_prev;
    x_prev = x, m2_prev = m2;
    step_from_m4(m4);
  };
  // The same step where vector t - 1 of the row is whole and vector t has its first lane: m_2 of
  // t - 1 from two loads of the row, one float apart, instead of an in-vector shift, which shares
  // the vector pipes with the max (7 max and 3 shifts a step at r = 32, against 8 and 2 with m_4
  // from four loads, and 7 and 4 with shifts alone). x_prev is not kept up to date by it. Only on
  // planes whose rows come from L2 or nearer (m4_from_loads): beyond, where each load waits for
  // memory, the shifts are faster (stop 44, with m_4 from four loads: lol_dilate at 1024 x 1024,
  // r = 16 and 32, 0.73-0.81x with the shifts; at 256 x 256 1.02-1.05x).
  auto step_in_row = [&](const float* row, int64_t t) LOL_INLINE_LAMBDA {
    const float* p = row + (t - 1) * V::width;
    const F x_t1 = _mm512_loadu_ps(p);
    const F m2 = join(x_t1, _mm512_loadu_ps(p + 1));          // vector t - 1
    const F m4 = join(m2_prev, lanes_ahead<2>(m2_prev, m2));  // t - 2
    if constexpr (kWhole) x_right = x_back3, x_back3 = x_back2, x_back2 = x_t1;
    m2_prev = m2;
    step_from_m4(m4);
  };
  // Output vector k of the row at out, made kLag steps after vector k came in.
  auto output = [&](float* out, int64_t k, __mmask16 lanes) LOL_INLINE_LAMBDA {
    if constexpr (kWhole) {
      F window = ring[0];
      for (int64_t range = kRangeVectors; range < kRing; range += kRangeVectors)
        window = join(window, ring[range]);
      store_lanes(out + k * V::width, lanes, join(window, x_right));
      return;
    }
    const F left = before(ring, std::integral_constant<int64_t, kLeftVectors>{},
                          std::integral_constant<int64_t, kLeftLanes>{});
    const F right = before(ring, std::integral_constant<int64_t, kRightVectors>{},
                           std::integral_constant<int64_t, kRightLanes>{});
    store_lanes(out + k * V::width, lanes, join(left, right));
  };
  // Step u of a row's block (kGap vectors of -inf, then the row's), u < kLag, makes output vector
  // vectors - kLag + u of the row before.
  float* previous_out = nullptr;
  auto previous = [&](int64_t u) LOL_INLINE_LAMBDA {
    if (previous_out) {
      output(previous_out, vectors - kLag + u,
             u == kLag - 1 ? tail_lanes : static_cast<__mmask16>(0xffff));
    }
  };
  // The row's vectors in: the first kLag steps (unrolled whole: each makes one of the row
  // before's outputs or none), then the loop, whose steps each make one of this row's outputs,
  // then the last vector (-inf beyond the row).
  auto row_steps = [&](const float* row, float* out, auto from_loads) LOL_INLINE_LAMBDA {
    constexpr bool kFromLoads = decltype(from_loads)::value;
    auto in = [&](int64_t k) LOL_INLINE_LAMBDA {  // 0 < k < vectors - 1
      if constexpr (kFromLoads) {
        step_in_row(row, k);
      } else {
        step(_mm512_loadu_ps(row + k * V::width));
      }
    };
    step(_mm512_loadu_ps(row));
    previous(kGap);
#pragma GCC unroll 8
    for (int64_t k = 1; k < kLag; ++k) {
      in(k);
      if (kGap + k < kLag) previous(kGap + k);
    }
    int64_t k = kLag;
#pragma GCC unroll 4
    for (; k + 1 < vectors; ++k) {
      in(k);
      output(out, k - kLag, 0xffff);
    }
    const F last = load_lanes(minus_inf, tail_lanes, row + k * V::width);
    if constexpr (kFromLoads) {
      step_in_row(row, k);  // m_2 of vector k - 1: lane 0 of vector k is in the row
      x_prev = last;
    } else {
      step(last);
    }
    output(out, k - kLag, 0xffff);
  };
  for (int64_t i = 0; i < h; ++i) {
    const float* row = a + i * w;
    float* out = t_out + i * t_stride;
#pragma GCC unroll 8
    for (int64_t u = 0; u < kGap; ++u) {
      step(minus_inf);
      previous(u);
    }
    if (m4_from_loads) {
      row_steps(row, out, std::true_type{});
    } else {
      row_steps(row, out, std::false_type{});
    }
    previous_out = out;
  }
  // After the last row, kLag steps of -inf make its last outputs.
#pragma GCC unroll 8
  for (int64_t u = 0; u < kLag; ++u) {
    step(minus_inf);
    previous(u);
  }
}

// The row pass in registers without indices for rows of four vectors (49 to 64 wide, DIAMOND's
// frames are 64) and r >= 32, where every window [j - r, j + r] reaches an end of the row: out[j]
// is P[j + r], the first maximum of columns 0 .. j + r, where j + r < w, and otherwise
// S[max(0, j - r)], that of columns j - r .. w - 1 (lanes beyond the row are -inf, which leaves
// both as they are, so P past the row's end and S before its start are the row's maximum). That
// takes P only in columns 32 .. 63 and S only in 0 .. 31: in-vector prefix maxima of vectors 2 and
// 3 and suffix maxima of 0 and 1 (four valignd and four max each), joined with the maxima of the
// vectors before or after them. (+) keeps the earlier operand on ties, as everywhere: the first
// maximum, the same bits as van Herk on the transposed plane, without its two transposes. At
// r = 32 the outputs are those four vectors as they are; at r = 33 .. 63 each output vector takes
// its lanes of P and of S by a two-source permute and a blend.
template <bool kHalf>
void dilate_rows_wide_four(const float* a, int64_t h, int64_t w, int64_t r, float* t_out,
                           int64_t t_stride) noexcept {
  using F = __m512;
  using I = __m512i;
  static_assert(kRowChunk == 4, "rows of four vectors");
  const int64_t tail = w - 3 * V::width;  // 1 .. 16 columns in the last vector
  const __mmask16 tail_lanes = static_cast<__mmask16>((1u << tail) - 1u);
  const F minus_inf = _mm512_set1_ps(kMinusInf);
  auto join = join_in_order;
  auto prefix = [&](F x) LOL_INLINE_LAMBDA {  // lane l: the first maximum of lanes 0 .. l
    x = join(lanes_ahead<V::width - 1>(minus_inf, x), x);
    x = join(lanes_ahead<V::width - 2>(minus_inf, x), x);
    x = join(lanes_ahead<V::width - 4>(minus_inf, x), x);
    return join(lanes_ahead<V::width - 8>(minus_inf, x), x);
  };
  auto suffix = [&](F x) LOL_INLINE_LAMBDA {  // lane l: the first maximum of lanes l .. 15
    x = join(x, lanes_ahead<1>(x, minus_inf));
    x = join(x, lanes_ahead<2>(x, minus_inf));
    x = join(x, lanes_ahead<4>(x, minus_inf));
    return join(x, lanes_ahead<8>(x, minus_inf));
  };
  const I last_lane = _mm512_set1_epi32(V::width - 1);
  // Beyond r = 32: output vector k's lanes of P (from P2, P3) and of S (from S0, S1), and which
  // lanes take P.
  I from_p[kRowChunk], from_s[kRowChunk];
  __mmask16 takes_p[kRowChunk];
  const I radius = _mm512_set1_epi32(static_cast<int>(r));
  for (int64_t k = 0; !kHalf && k < kRowChunk; ++k) {
    const I j = _mm512_add_epi32(lane_indices(), _mm512_set1_epi32(static_cast<int>(k * V::width)));
    from_p[k] = _mm512_sub_epi32(
        _mm512_min_epi32(_mm512_add_epi32(j, radius), _mm512_set1_epi32(4 * V::width - 1)),
        _mm512_set1_epi32(2 * V::width));
    from_s[k] = _mm512_max_epi32(_mm512_sub_epi32(j, radius), _mm512_setzero_si512());
    takes_p[k] = _mm512_cmplt_epi32_mask(_mm512_add_epi32(j, radius),
                                         _mm512_set1_epi32(static_cast<int>(w)));
  }
  for (int64_t i = 0; i < h; ++i) {
    const float* row = a + i * w;
    float* out = t_out + i * t_stride;
    const F suffix0 = suffix(_mm512_loadu_ps(row));
    const F suffix1 = suffix(_mm512_loadu_ps(row + V::width));
    const F prefix2 = prefix(_mm512_loadu_ps(row + 2 * V::width));
    const F prefix3 = prefix(load_lanes(minus_inf, tail_lanes, row + 3 * V::width));
    // The first maxima of columns 0 .. 31 and of 32 .. 63, in every lane.
    const F max01 = _mm512_broadcastss_ps(_mm512_castps512_ps128(join(suffix0, suffix1)));
    const F max23 = _mm512_permutexvar_ps(last_lane, join(prefix2, prefix3));
    const F s1 = join(suffix1, max23);
    const F s0 = join(suffix0, _mm512_broadcastss_ps(_mm512_castps512_ps128(s1)));
    const F p2 = join(max01, prefix2);
    const F p3 = join(_mm512_permutexvar_ps(last_lane, p2), prefix3);
    if constexpr (kHalf) {
      _mm512_storeu_ps(out, p2);
      _mm512_storeu_ps(out + V::width, p3);
      _mm512_storeu_ps(out + 2 * V::width, s0);
      store_lanes(out + 3 * V::width, tail_lanes, s1);
    } else {
      for (int64_t k = 0; k < kRowChunk; ++k) {
        // Most output vectors take only P or only S (all but one at r >= 48): branches the same
        // for every row of the plane.
        F v;
        if (takes_p[k] == 0) {
          v = _mm512_permutex2var_ps(s0, from_s[k], s1);
        } else if (takes_p[k] == 0xffff) {
          v = _mm512_permutex2var_ps(p2, from_p[k], p3);
        } else {
          v = _mm512_mask_blend_ps(takes_p[k], _mm512_permutex2var_ps(s0, from_s[k], s1),
                                   _mm512_permutex2var_ps(p2, from_p[k], p3));
        }
        store_lanes(out + k * V::width, k == kRowChunk - 1 ? tail_lanes : __mmask16{0xffff}, v);
      }
    }
  }
}

// Calls dilate_rows_in_registers for r in [1, kInRegistersMaxRadius].
template <int64_t kRadius = 1>
void dilate_rows_in_registers_at(int64_t r, const float* a, int64_t h, int64_t w, float* t,
                                 int64_t t_stride, float* argcol) noexcept {
  if constexpr (kRadius <= kInRegistersMaxRadius) {
    if (r == kRadius) {
      if (argcol) return dilate_rows_in_registers<kRadius, true>(a, h, w, t, t_stride, argcol);
      return dilate_rows_in_registers<kRadius, false>(a, h, w, t, t_stride, nullptr);
    }
    dilate_rows_in_registers_at<kRadius + 1>(r, a, h, w, t, t_stride, argcol);
  } else {
    __builtin_trap();
  }
}

template <int64_t kRadius = kInRegistersMaxRadius + 1>
void dilate_rows_streaming_at(int64_t r, const float* a, int64_t h, int64_t w, float* t,
                              int64_t t_stride, bool m4_from_loads) noexcept {
  if constexpr (kRadius <= kStreamingMaxRadius) {
    if (r == kRadius) return dilate_rows_streaming<kRadius>(a, h, w, t, t_stride, m4_from_loads);
    dilate_rows_streaming_at<kRadius + 1>(r, a, h, w, t, t_stride, m4_from_loads);
  } else {
    __builtin_trap();
  }
}
#endif

// Column pass, direct, 1 <= r <= kDirectMaxRadius: out[i] = max t[max(0, i-r) .. min(h-1, i+r)].
inline void dilate_columns_direct(const float* t, int64_t h, int64_t w, int64_t r, float* out,
                                  float* argrow) noexcept {
  const bool want_index = argrow != nullptr;
  // Interior output rows i_first .. i_last one at a time (those the blocks of four below leave),
  // whose windows are whole: 2r + 1 rows from i - r.
  auto rows = [&](int64_t i_first, int64_t i_last) {
    with_taps(2 * r + 1, [&](auto taps) LOL_INLINE_LAMBDA {
      for (int64_t i = i_first; i <= i_last; ++i) {
        const int64_t lo = i - r;
        const float* first = t + lo * w;
        constexpr int64_t kTaps = decltype(taps)::value;
        if (!want_index) {
          window_max<kTaps>([first, w](int64_t k) LOL_INLINE_LAMBDA { return first + k * w; }, w,
                            out + i * w);
          continue;
        }
        for_each_lane_group_overlap(w, [&](auto ops, int64_t j, auto lanes) LOL_INLINE_LAMBDA {
          using O = decltype(ops);
          constexpr int64_t kLanes = decltype(lanes)::value;
          typename O::F best[kLanes], index[kLanes];
          for (int64_t u = 0; u < kLanes; ++u)
            best[u] = O::load(first + j + u * O::width);

          for (int64_t u = 0; u < kLanes; ++u)
            index[u] = O::set(index_bits(lo));
          for (int64_t k = 1; k < kTaps; ++k) {
            const auto row_index = O::set(index_bits(lo + k));
            for (int64_t u = 0; u < kLanes; ++u) {
              const auto v = O::load(first + k * w + j + u * O::width);
              const auto greater = v > best[u];
              best[u] = O::max(v, best[u]);
              index[u] = O::select(greater, row_index, index[u]);
            }
          }
          for (int64_t u = 0; u < kLanes; ++u) {
            O::store(out + i * w + j + u * O::width, best[u]);
            O::store(argrow + i * w + j + u * O::width, index[u]);
          }
        });
      }
    });
  };
  const int64_t interior_first = min_i64(r, h), interior_last = h - 1 - r;
  const int64_t bottom_first = max_i64(interior_last + 1, interior_first);
  // The rows whose windows the plane's top or bottom clips, as running maxima: going down, a top
  // row's window is the one above plus a row at its end (which wins only when greater); going up,
  // a bottom row's is the one below plus a row at its start (which wins ties). The first maximum
  // of each window, as the direct scan finds it: the same bits. Each clipped row scanned whole
  // cost the loss at (32, 3, 64, 64), r = 4, about 3 %.
  for_each_lane_overlap(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
    using O = decltype(ops);
    using F = typename O::F;
    auto at = [&](int64_t row) LOL_INLINE_LAMBDA { return O::load(t + row * w + j); };
    auto put = [&](int64_t i, F value, F index) LOL_INLINE_LAMBDA {
      O::store(out + i * w + j, value);
      if (want_index) O::store(argrow + i * w + j, index);
    };
    auto append = [&](F& value, F& index, int64_t row) LOL_INLINE_LAMBDA {
      const F v = at(row);
      if (!want_index) {
        value = O::max(v, value);
        return;
      }
      const auto greater = v > value;
      value = O::max(v, value);
      index = O::select(greater, O::set(index_bits(row)), index);
    };
    auto prepend = [&](F& value, F& index, int64_t row) LOL_INLINE_LAMBDA {
      const F v = at(row);
      if (!want_index) {
        value = O::max(value, v);
        return;
      }
      const auto keep = value > v;
      value = O::max(value, v);
      index = O::select(keep, index, O::set(index_bits(row)));
    };
    if (interior_first > 0) {
      F value = at(0), index = O::set(index_bits(0));
      for (int64_t k = 1; k <= min_i64(r, h - 1); ++k)
        append(value, index, k);
      put(0, value, index);
      for (int64_t i = 1; i < interior_first; ++i) {
        if (i + r <= h - 1) append(value, index, i + r);
        put(i, value, index);
      }
    }
    if (bottom_first < h) {
      const int64_t lo = max_i64(h - 1 - r, 0);
      F value = at(lo), index = O::set(index_bits(lo));
      for (int64_t k = lo + 1; k < h; ++k)
        append(value, index, k);
      put(h - 1, value, index);
      for (int64_t i = h - 2; i >= bottom_first; --i) {
        if (i - r >= 0) prepend(value, index, i - r);
        put(i, value, index);
      }
    }
  });
  int64_t blocks_end = interior_first;  // the interior four rows at a time
  if (interior_first + 3 <= interior_last && (!want_index || h < kFloatIndexLimit)) {
    with_taps(2 * r + 1, [&](auto taps) LOL_INLINE_LAMBDA {
      for (; blocks_end + 3 <= interior_last; blocks_end += 4) {
        const float* first = t + (blocks_end - r) * w;
        auto row = [first, w](int64_t k) LOL_INLINE_LAMBDA { return first + k * w; };
        if (want_index) {
          window_max_four_indexed<decltype(taps)::value>(
              row, blocks_end - r, w, out + blocks_end * w, argrow + blocks_end * w, w);
        } else {
          window_max_four<decltype(taps)::value>(row, w, out + blocks_end * w, w);
        }
      }
    });
  }
  if (blocks_end <= interior_last) rows(blocks_end, interior_last);
}

// Both passes direct, without indices, on a plane too large for the row maxima to stay in cache:
// rolling. Row maxima go to a ring of 2r + 1 rows, and each output row is taken from the ring as
// soon as the rows of its window are in, so the row maxima never leave L1 (a plane of them would
// be written to and read back from beyond L2). Same scans, same order, same bits.
inline void dilate_plane_rolling(const float* a, int64_t h, int64_t w, int64_t rh, int64_t rv,
                                 float* out, float* ring, int64_t ring_stride,
                                 float* pad) noexcept {
  const int64_t slots = 2 * rv + 4;  // the rows of four windows (only h of them are ever made)
  int64_t made = 0;                  // rows of row maxima made so far
  const float* window[2 * kDirectMaxRadius + 4];  // its rows in ascending order: the tie rule
  fill_floats(kMinusInf, rh, pad);
  fill_floats(kMinusInf, rh, pad + rh + w);
  for (int64_t i = 0; i < h;) {
    const bool four = i >= rv && i + 3 + rv <= h - 1;  // four whole windows
    const int64_t lo = max_i64(i - rv, 0), hi = min_i64(i + (four ? 3 : 0) + rv, h - 1);
    for (; made <= hi; ++made) {
      with_taps(2 * rh + 1, [&](auto taps) LOL_INLINE_LAMBDA {
        row_max_values<decltype(taps)::value>(a, h, w, made, ring + (made % slots) * ring_stride,
                                              pad);
      });
    }
    for (int64_t k = lo; k <= hi; ++k)
      window[k - lo] = ring + (k % slots) * ring_stride;
    auto row = [&](int64_t k) LOL_INLINE_LAMBDA { return window[k]; };
    if (four) {
      with_taps(2 * rv + 1, [&](auto taps) LOL_INLINE_LAMBDA {
        window_max_four<decltype(taps)::value>(row, w, out + i * w, w);
      });
      i += 4;
      continue;
    }
    with_taps(hi - lo + 1, [&](auto taps) LOL_INLINE_LAMBDA {
      window_max<decltype(taps)::value>(row, w, out + i * w);
    });
    ++i;
  }
}

// Van Herk / Gil-Werman with register chains: out[i] = max t[max(0, i - r) .. min(n - 1, i + r)]
// for the n rows of a strip (rows `stride` apart in t, `out_stride` in out), vectorised across its
// columns; with indices, out_index[i] = the first row reaching that maximum. Padded with -inf,
// p[j] = t[j - r], the window of output i is p[i .. i + 2r]: it ends in the block of k = 2r + 1
// after the one it starts in (or fills its block), so
//   out[i] = max(S[i], G[i + 2r]),
// S the running maximum backward to the end of i's block, G forward from the start of the next.
// One sweep of a block runs G over it (with the previous block's S, from memory) and S over it
// backward (into the other buffer, for the next sweep): two independent chains in registers. Per
// pixel: two loads of t, a load and a store of S, a store of out, three max (with indices, three
// compares and six selects, and S's and out's indices stored too).
//
// Ties: G keeps its earlier value (v > g), S takes the earlier row (v >= s), and the combination
// takes S, which covers the earlier rows (s >= g): the first row among equal values wins, the tie
// rule of the direct scan, with the same bits (-0 and +0 included).

// What a chain carries: a value (ValueChain) or a value and the row it came from (IndexedChain).
// `parts` is the number of floats per element in the S buffers, each part a buffer of its own
// (`part_stride` floats apart).
template <class Ops>
struct ValueChain {
  using O = Ops;
  static constexpr int64_t parts = 1;
  typename O::F value;
  static ValueChain minus_inf() noexcept { return {O::set(kMinusInf)}; }
  static ValueChain input(const float* p, float /*row*/) noexcept { return {O::load(p)}; }
  static ValueChain load(const float* p, int64_t /*part_stride*/) noexcept { return {O::load(p)}; }
  void store(float* p, int64_t /*part_stride*/) const noexcept { O::store(p, value); }
  void store_output(float* p, float* /*index*/) const noexcept { O::store(p, value); }
  void forward(const ValueChain& x) noexcept { value = O::max(x.value, value); }
  void backward(const ValueChain& x) noexcept { value = O::max(value, x.value); }
  static ValueChain combine(const ValueChain& s, const ValueChain& g) noexcept {
    return {O::max(g.value, s.value)};
  }
};

template <class Ops>
struct IndexedChain {
  using O = Ops;
  static constexpr int64_t parts = 2;
  typename O::F value, index;
  static IndexedChain minus_inf() noexcept { return {O::set(kMinusInf), O::set(index_bits(-1))}; }
  static IndexedChain input(const float* p, float row) noexcept {
    return {O::load(p), O::set(row)};
  }
  static IndexedChain load(const float* p, int64_t part_stride) noexcept {
    return {O::load(p), O::load(p + part_stride)};
  }
  void store(float* p, int64_t part_stride) const noexcept {
    O::store(p, value);
    O::store(p + part_stride, index);
  }
  void store_output(float* p, float* index_out) const noexcept {
    O::store(p, value);
    O::store(index_out, index);
  }
  void forward(const IndexedChain& x) noexcept {
    const auto greater = x.value > value;
    value = O::select(greater, x.value, value);
    index = O::select(greater, x.index, index);
  }
  // "Not less" rather than ">=": the same for numbers, and a NaN (a is not checked) is taken
  // too, so that S, which starts at -inf with no row, always holds a real row's index.
  void backward(const IndexedChain& x) noexcept {
    const auto at_least = !(x.value < value);
    value = O::select(at_least, x.value, value);
    index = O::select(at_least, x.index, index);
  }
  // S when not less than G (a NaN S included): G may still be -inf with no row.
  static IndexedChain combine(const IndexedChain& s, const IndexedChain& g) noexcept {
    const auto take_s = !(s.value < g.value);
    return {O::select(take_s, s.value, g.value), O::select(take_s, s.index, g.index)};
  }
};

// van_herk_group's windows when each reaches an end of the column (2r >= n - 1): out[i] is
// G[i + r] = max t[0 .. i + r] for i <= n - 1 - r, S[i - r] = max t[i - r .. n - 1] for i >= r,
// and between those (when 2r > n - 1) the whole column's maximum. One sweep runs G forward and S
// backward side by side and writes each output once, with no S buffer: per pixel two loads, two
// max and a store, against van Herk's three loads and two stores (lol_dilate of a 64 x 64 plane at
// r = 32 took 0.62x). G keeps the earlier row on ties and S takes it, so both give the first row,
// as van Herk's blocks do.
template <class Chain, int64_t Group>
__attribute__((noinline)) inline void van_herk_group_wide(const float* t, int64_t n, int64_t stride,
                                                          int64_t r, float* out, float* out_index,
                                                          int64_t out_stride) noexcept {
  using O = typename Chain::O;
  auto input = [&](int64_t row, int64_t c) {
    return Chain::input(t + row * stride + c * O::width, index_bits(row));
  };
  auto put = [&](int64_t i, int64_t c, const Chain& x) {
    const int64_t at = i * out_stride + c * O::width;
    x.store_output(out + at, out_index ? out_index + at : nullptr);
  };
  Chain s[Group], g[Group];
  for (int64_t c = 0; c < Group; ++c) {
    g[c] = input(0, c);
    s[c] = input(n - 1, c);
  }
  for (int64_t q = 0; q < n; ++q) {
    for (int64_t c = 0; c < Group; ++c) {
      if (q > 0) {
        g[c].forward(input(q, c));
        s[c].backward(input(n - 1 - q, c));
      }
      if (q >= r) {
        put(q - r, c, g[c]);
        put(n - 1 - q + r, c, s[c]);
      }
    }
  }
  for (int64_t i = n - r; i < r; ++i) {
    for (int64_t c = 0; c < Group; ++c)
      put(i, c, g[c]);
  }
}

// One block's S in van_herk_group's buffer of 2r + 1 rows: row q at first + q * step. The
// blocks alternate between the rows in order and reversed, so that each sweep writes the next
// block's S (its rows k - 1 down to 0) into the rows of this block's S that it has read (its
// rows 0 up to k - 1): one buffer, not two. At r = 32 with groups of four vectors that is 16.6 KB
// of L1 instead of 33 KB, beside the block's 16.6 KB of row maxima, which the sweep reads twice.
struct SuffixRows {
  float* first;
  int64_t step;
  float* row(int64_t q) const noexcept { return first + q * step; }
  // The next block's S: its row q is this block's row k - 1 - q.
  SuffixRows flipped(int64_t k) const noexcept { return {first + (k - 1) * step, -step}; }
};

// The addressing of van_herk_group's sweeps: p[j] = t[j - r] (rows `stride` apart), the S
// buffer's rows of Group vectors (Chain::parts buffers of (2r + 1) rows, part_stride() apart) and
// the output rows.
template <class Chain, int64_t Group>
struct VanHerkRows {
  using O = typename Chain::O;
  static constexpr int64_t kWidth = Group * O::width;
  const float* t;
  int64_t stride, r;
  float* out;
  float* out_index;  // null without indices
  int64_t out_stride;

  int64_t part_stride() const noexcept { return (2 * r + 1) * kWidth; }
  Chain input(int64_t j, int64_t c) const noexcept {
    return Chain::input(t + (j - r) * stride + c * O::width, index_bits(j - r));
  }
  Chain s_at(const SuffixRows& buffer, int64_t q, int64_t c) const noexcept {
    return Chain::load(buffer.row(q) + c * O::width, part_stride());
  }
  void s_put(const SuffixRows& buffer, int64_t q, int64_t c, const Chain& x) const noexcept {
    x.store(buffer.row(q) + c * O::width, part_stride());
  }
  void put(int64_t i, int64_t c, const Chain& x) const noexcept {
    const int64_t at = i * out_stride + c * O::width;
    x.store_output(out + at, out_index ? out_index + at : nullptr);
  }
};

// One sweep of van_herk_group whose block (rows next = start + k .. next + k - 1 of p) crosses
// the plane's end: G and S each in ranges of q with no check per row. p[next + q] is real for
// q < real_rows; G's outputs are start + 1 .. start + g_outputs; S's rows below n - next are
// stored. The same operations in the same order as one sweep with a check per row: the same
// bits. Checked sweeps cost about 1.5x the inner ones per row (half the outputs at 256 x 256,
// r = 32), and out of line, so that the inner sweeps' registers stay as they were (inlined, the
// 64 x 64 dilation at r = 3 took 1.10x).
template <class Chain, int64_t Group>
__attribute__((noinline)) void van_herk_block_at_end(const VanHerkRows<Chain, Group> rows,
                                                     int64_t n, int64_t start,
                                                     const SuffixRows s_this,
                                                     const SuffixRows s_next) noexcept {
  const int64_t r = rows.r;
  auto input = [&](int64_t j, int64_t c) { return rows.input(j, c); };
  auto s_at = [&](const SuffixRows& buffer, int64_t q, int64_t c) {
    return rows.s_at(buffer, q, c);
  };
  auto s_put = [&](const SuffixRows& buffer, int64_t q, int64_t c, const Chain& x) {
    rows.s_put(buffer, q, c, x);
  };
  auto put = [&](int64_t i, int64_t c, const Chain& x) { rows.put(i, c, x); };
  const int64_t k = 2 * r + 1, next = start + k;
  const int64_t real_rows = r + n - next;
  const int64_t g_outputs = min_i64(k - 1, n - 1 - start);
  const int64_t g_real = max_i64(0, min_i64(real_rows, g_outputs));
  Chain s[Group], g[Group];
  for (int64_t c = 0; c < Group; ++c)
    g[c] = Chain::minus_inf();
  for (int64_t q = 0; q < g_real; ++q) {
    for (int64_t c = 0; c < Group; ++c) {
      if (q == 0)
        g[c] = input(next, c);
      else
        g[c].forward(input(next + q, c));
      put(start + q + 1, c, Chain::combine(s_at(s_this, q + 1, c), g[c]));
    }
  }
  for (int64_t q = g_real; q < g_outputs; ++q) {
    for (int64_t c = 0; c < Group; ++c)
      put(start + q + 1, c, Chain::combine(s_at(s_this, q + 1, c), g[c]));
  }
  if (next >= n) return;            // no output starts in the block: nothing needs its S
  const int64_t stored = n - next;  // 1 .. k - 1: the block ends beyond the plane
  for (int64_t c = 0; c < Group; ++c)
    s[c] = Chain::minus_inf();
  for (int64_t q_back = min_i64(real_rows, k) - 1; q_back >= stored; --q_back) {
    for (int64_t c = 0; c < Group; ++c)
      s[c].backward(input(next + q_back, c));
  }
  for (int64_t q_back = stored - 1; q_back >= 0; --q_back) {
    for (int64_t c = 0; c < Group; ++c) {
      s[c].backward(input(next + q_back, c));
      s_put(s_next, q_back, c, s[c]);
    }
  }
  for (int64_t c = 0; c < Group; ++c)
    put(next, c, s[c]);  // output `next` fills its block
}

// `Group` vectors of Chain::O side by side (independent chains), for 2r < n - 1 (the wider
// windows are van_herk_group_wide's), so that a block is shorter than the column. suffix holds
// Chain::parts (2r + 1) rows of Group * O::width floats; out_index is ignored without indices.
template <class Chain, int64_t Group>
inline void van_herk_group(const float* t, int64_t n, int64_t stride, int64_t r, float* out,
                           float* out_index, int64_t out_stride, float* suffix) noexcept {
  const VanHerkRows<Chain, Group> rows{t, stride, r, out, out_index, out_stride};
  const int64_t k = 2 * r + 1;
  auto input = [&](int64_t j, int64_t c) { return rows.input(j, c); };
  auto s_at = [&](const SuffixRows& buffer, int64_t q, int64_t c) {
    return rows.s_at(buffer, q, c);
  };
  auto s_put = [&](const SuffixRows& buffer, int64_t q, int64_t c, const Chain& x) {
    rows.s_put(buffer, q, c, x);
  };
  auto put = [&](int64_t i, int64_t c, const Chain& x) { rows.put(i, c, x); };
  Chain s[Group], g[Group];
  // Block 0's S, backward.
  for (int64_t c = 0; c < Group; ++c)
    s[c] = g[c] = Chain::minus_inf();
  SuffixRows s_next{suffix, rows.kWidth};  // block 0's, its rows in order
  for (int64_t q = k - 1; q >= 0; --q) {
    if (q >= r) {  // p[q] is real (k - 1 = 2r < r + n)
      for (int64_t c = 0; c < Group; ++c)
        s[c].backward(input(q, c));
    }
    for (int64_t c = 0; c < Group; ++c)
      s_put(s_next, q, c, s[c]);
  }
  for (int64_t c = 0; c < Group; ++c)
    put(0, c, s[c]);  // output 0 fills block 0: S alone
  for (int64_t start = 0; start + 1 < n; start += k) {
    // Each row of s_next is written after the sweep has read the row of s_this it takes.
    const SuffixRows s_this = s_next;
    s_next = s_this.flipped(k);
    const int64_t next = start + k;  // the block G runs over, whose S is made for the next sweep
    if (next + k <= n) {
      // The next block lies inside the plane: every row is real and every output exists.
      for (int64_t c = 0; c < Group; ++c) {
        g[c] = input(next, c);
        s[c] = input(next + k - 1, c);
        s_put(s_next, k - 1, c, s[c]);
        put(start + 1, c, Chain::combine(s_at(s_this, 1, c), g[c]));
      }
      for (int64_t q = 1; q + 1 < k; ++q) {
        for (int64_t c = 0; c < Group; ++c) {
          g[c].forward(input(next + q, c));
          put(start + q + 1, c, Chain::combine(s_at(s_this, q + 1, c), g[c]));
          s[c].backward(input(next + k - 1 - q, c));
          s_put(s_next, k - 1 - q, c, s[c]);
        }
      }
      for (int64_t c = 0; c < Group; ++c) {
        s[c].backward(input(next, c));
        s_put(s_next, 0, c, s[c]);
        put(next, c, s[c]);  // output `next` fills its block
      }
      continue;
    }
    van_herk_block_at_end(rows, n, start, s_this, s_next);
  }
}

template <class Chain, int64_t Group, bool Wide>
inline void van_herk_sweep(const float* t, int64_t n, int64_t stride, int64_t r, float* out,
                           float* out_index, int64_t out_stride, float* suffix) noexcept {
  if constexpr (Wide) {
    van_herk_group_wide<Chain, Group>(t, n, stride, r, out, out_index, out_stride);
  } else {
    van_herk_group<Chain, Group>(t, n, stride, r, out, out_index, out_stride, suffix);
  }
}

static_assert(4 * V::width <= kVanHerkGroupFloats, "van Herk's groups fit its scratch");

// van_herk_group over the w columns of a strip: four vectors at a time, then two, then one, then
// single lanes. suffix: Chain::parts (2r + 1) kVanHerkGroupFloats floats (none when Wide). Two
// side by side are the row pass's 16-row strips on AVX2: one vector at a time, each sweep waited on
// its own chains (Zen 3: the value-only dilation at r = 8-32 took 0.77-0.93x with pairs). Wide:
// every window reaches an end of the column (van_herk_group_wide).
template <template <class> class Chain, bool Wide>
inline void van_herk_columns(const float* t, int64_t n, int64_t w, int64_t stride, int64_t r,
                             float* out, float* out_index, int64_t out_stride,
                             float* suffix) noexcept {
  auto index_at_column = [&](int64_t c) { return out_index ? out_index + c : nullptr; };
  int64_t c = 0;
  if constexpr (V::width > 1) {
    for (; c + 4 * V::width <= w; c += 4 * V::width) {
      van_herk_sweep<Chain<V>, 4, Wide>(t + c, n, stride, r, out + c, index_at_column(c),
                                        out_stride, suffix);
    }
    for (; c + 2 * V::width <= w; c += 2 * V::width) {
      van_herk_sweep<Chain<V>, 2, Wide>(t + c, n, stride, r, out + c, index_at_column(c),
                                        out_stride, suffix);
    }
    for (; c + V::width <= w; c += V::width) {
      van_herk_sweep<Chain<V>, 1, Wide>(t + c, n, stride, r, out + c, index_at_column(c),
                                        out_stride, suffix);
    }
    if (overlap_tail(c, w)) {
      // The last columns in one more vector, moved back to end at w: the columns it does again
      // get the same bits again (each column's chains are its own).
      c = w - V::width;
      van_herk_sweep<Chain<V>, 1, Wide>(t + c, n, stride, r, out + c, index_at_column(c),
                                        out_stride, suffix);
      return;
    }
  }
  for (; c + 4 <= w; c += 4) {
    van_herk_sweep<Chain<ScalarOps>, 4, Wide>(t + c, n, stride, r, out + c, index_at_column(c),
                                              out_stride, suffix);
  }
  for (; c < w; ++c) {
    van_herk_sweep<Chain<ScalarOps>, 1, Wide>(t + c, n, stride, r, out + c, index_at_column(c),
                                              out_stride, suffix);
  }
}

// With indices into out_index when it is not null.
inline void van_herk(const float* t, int64_t n, int64_t w, int64_t stride, int64_t r, float* out,
                     float* out_index, int64_t out_stride, float* suffix) noexcept {
  const bool wide = 2 * r >= n - 1;
  if (out_index && wide) {
    van_herk_columns<IndexedChain, true>(t, n, w, stride, r, out, out_index, out_stride, suffix);
  } else if (out_index) {
    van_herk_columns<IndexedChain, false>(t, n, w, stride, r, out, out_index, out_stride, suffix);
  } else if (wide) {
    van_herk_columns<ValueChain, true>(t, n, w, stride, r, out, nullptr, out_stride, suffix);
  } else {
    van_herk_columns<ValueChain, false>(t, n, w, stride, r, out, nullptr, out_stride, suffix);
  }
}

inline void dilate_plane(const float* a, int64_t h, int64_t w, int64_t radius, float* out,
                         float* argcol, float* argrow, float* scratch) noexcept {
  const int64_t rh = min_i64(radius, w - 1);  // a window of r >= w - 1 already spans the row
  const int64_t rv = min_i64(radius, h - 1);
  const bool want_index = argcol != nullptr;
  const int64_t direct_max = direct_max_radius(h, w, want_index);
  // The row maxima, h rows of w. When both passes are van Herk they are padded to t_stride: with
  // a power-of-two width, rows a multiple of 4 KB apart share an L1 set, which the transposed
  // stores and the column pass's reads then thrash.
  const int64_t column_direct_max = max_i64(direct_max, kDirectMaxRadiusColumns);
  const int64_t t_stride = rh > direct_max && rv > column_direct_max ? w + kVanHerkRowPad : w;
  float* t = scratch;
  float* rows = t + h * w + h * kVanHerkRowPad;
  float* van_herk_buffers = rows + 6 * w + 2 * kDirectMaxRadius;
#ifdef LOL_TARGET_AVX512
  const int64_t rolling_max = min_i64(direct_max, kRollingMaxRadiusInRegisters);
#else
  const int64_t rolling_max = direct_max;
#endif
  if (!want_index && rh >= 1 && rh <= rolling_max && rv >= 1 && rv <= rolling_max &&
      h * w >= kRollingMinPixels) {
    dilate_plane_rolling(a, h, w, rh, rv, out, t, w + kVanHerkRowPad, rows);
    return;
  }
  // Row pass.
  if (rh == 0) {
    copy_floats(a, h * w, t);
    if (want_index) {
      for (int64_t i = 0; i < h; ++i) {
        for (int64_t j = 0; j < w; ++j)
          argcol[i * w + j] = index_bits(j);
      }
    }
#ifdef LOL_TARGET_AVX512
  } else if (rh <= kInRegistersMaxRadius && (!want_index || w < kFloatIndexLimit)) {
    dilate_rows_in_registers_at(rh, a, h, w, t, t_stride, argcol);
  } else if (!want_index && rh <= kStreamingMaxRadius && w > streaming_lag(rh) * V::width) {
    dilate_rows_streaming_at(rh, a, h, w, t, t_stride, h * w < kStreamingShiftsMinPixels);
  } else if (!want_index && rh >= 2 * V::width && w > 3 * V::width && w <= 4 * V::width) {
    // Rows of four vectors at r >= 32: every window reaches an end of its row (lol_dilate of a
    // 64 x 64 plane took 0.72-0.81x at r = 32 against the transposes and van Herk below).
    if (rh == 2 * V::width) {
      dilate_rows_wide_four<true>(a, h, w, rh, t, t_stride);
    } else {
      dilate_rows_wide_four<false>(a, h, w, rh, t, t_stride);
    }
#endif
  } else if (rh <= direct_max) {
    dilate_rows_direct(a, h, w, rh, t, argcol, rows);
  } else {
    // The row pass is the column pass of the transposed plane, a strip of kVanHerkRowStrip rows
    // at a time: van Herk vectorised along what were the columns, its smallest-row tie rule the
    // smallest column here.
    constexpr int64_t kStrip = kVanHerkRowStrip;
    float* a_t = van_herk_buffers;  // each w x kStrip
    float* t_t = a_t + kStrip * w;
    float* index_t = t_t + kStrip * w;
    float* suffix = index_t + kStrip * w;
    for (int64_t i0 = 0; i0 < h; i0 += kStrip) {
      const int64_t strip = min_i64(kStrip, h - i0);
      transpose(a + i0 * w, strip, w, w, a_t, kStrip);
      van_herk(a_t, w, strip, kStrip, rh, t_t, want_index ? index_t : nullptr, kStrip, suffix);
      transpose(t_t, w, strip, kStrip, t + i0 * t_stride, t_stride);
      if (want_index) transpose(index_t, w, strip, kStrip, argcol + i0 * w, w);
    }
  }
  // Column pass.
  if (rv == 0) {
    copy_floats(t, h * w, out);
    if (want_index) {
      for (int64_t i = 0; i < h; ++i)
        fill_floats(index_bits(i), w, argrow + i * w);
    }
  } else if (rv <= column_direct_max) {
    dilate_columns_direct(t, h, w, rv, out, argrow);
  } else {
    van_herk(t, h, w, t_stride, rv, out, argrow, w, van_herk_buffers);
  }
}

// One lane at a time (the scalar target) the gather's compare per tap is a branch it cannot
// predict, and the scatter wins at every radius (measured: the loss at r = 4 took 13.5 ms with
// the gather, against 9.8 ms at r = 8 with the scatter).
constexpr bool kGatherAtAll = V::width > 1;

// The vector-Jacobian product of dilate_plane, from its arg-max indices: grad = routed, or
// grad += routed when accumulate. It undoes the two passes in reverse: each seed goes to the row
// of its column-window arg-max (tg, the row maxima's gradient), then each of those to the column
// of its row-window arg-max. Sums run in a fixed order, from +0:
//   tg[k][j]   = sum over i ascending with argrow[i][j] = k of seed[i][j]
//   grad[k][c] = sum over j ascending with argcol[k][j] = c of tg[k][j]
// For r <= kGatherMaxRadius each pass gathers, vectorised: output k looks at the 2r + 1 inputs
// that could have picked it. Beyond, on the scalar target, and for sparse seeds (seeds_sparse()),
// it scatters the nonzero seeds one at a time in the same order. When accumulating (the loss),
// sparse seeds skip the stages and go straight into grad at their arg-max, in row-major order.

// target(l) += values[l] for l ascending in [0, n), skipping the zeros (the loss's vanish seeds
// are nonzero only near prev's edges): a sum from +0 is never -0, so adding +0 or -0 would leave
// its bits as they are. A vector at a time, its nonzero lanes found from a compare's bit mask.
// (Listing the nonzero lanes first, without a branch, costs the loss 7% at r = 4: its seeds lie
// along edges, so the branches here repeat from row to row, and the CPU predicts them.)
template <class Target>
LOL_ALWAYS_INLINE void scatter_nonzero(const float* values, int64_t n, Target target) noexcept {
  for_each_lane(n, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
    using O = decltype(ops);
    uint32_t lanes = O::nonzero_lanes(O::load(values + j));
    if (lanes == (1u << O::width) - 1) {  // dense seeds: no bit scan
      for (int64_t l = j; l < j + O::width; ++l)
        target(l) += values[l];
      return;
    }
    for (; lanes != 0; lanes &= lanes - 1) {
      const int64_t l = j + __builtin_ctz(lanes);
      target(l) += values[l];
    }
  });
}

// Whether the seeds are sparse enough for the scatter to beat the gather's 2r + 1 taps per pixel:
// fewer than (2r + 1) / kScatterTapsPerSeed nonzero. The limit lies between the crossovers
// measured on AVX-512: about (2r + 1) / 90 for seeds at random pixels (the scatter's worst case:
// its branches on each vector's lanes are unpredictable), and above 8 % at every r for the loss's
// vanish seeds, which lie along prev's edges (benchmarks/performance_notes.md).
constexpr int64_t kScatterTapsPerSeed = 45;
// kDirectTapsPerSeed (kernel_table.hpp) is the same limit when the seeds go straight into an
// accumulated gradient (the loss's), which costs less per seed than the two stages. Measured on
// AVX2 (the loss, calls of two builds interleaved, medians): on the loss's own seeds the direct
// scatter takes 0.92x at r = 1 (8 % nonzero), 0.86-0.90x at r = 2, 0.91x at r = 4; on seeds at
// random pixels it loses to the gather by 6-7 % at r = 1 with 15 % nonzero and at r = 2 with
// 24 %, and ties at r = 4 with 33 %.
// How many of row[0, w) are nonzero.
LOL_ALWAYS_INLINE int64_t nonzero_in_row(const float* row, int64_t w) noexcept {
  int64_t count = 0;
  for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
    using O = decltype(ops);
    count += __builtin_popcount(O::nonzero_lanes(O::load(row + j)));
  });
  return count;
}

inline bool seeds_sparse(const float* seed, int64_t h, int64_t w, int64_t radius,
                         int64_t taps_per_seed = kScatterTapsPerSeed) noexcept {
  const int64_t allowed = (2 * radius + 1) * h * w / taps_per_seed;
  int64_t count = 0;
  for (int64_t i = 0; i < h && count < allowed; ++i)
    count += nonzero_in_row(seed + i * w, w);
  return count < allowed;
}

#if defined(LOL_TARGET_AVX512) || defined(LOL_TARGET_AVX2)
// The second step of add_listed (both targets): group g holds the seeds values[starts[g],
// starts[g + 1]) (one to four), all with the target targets[g]; each is one load, its seeds added
// one after another (the lanes past its end are -0, which adds nothing to any sum, -0 and +0
// included), and one store. A run's next group loads what its last one stored.
LOL_ALWAYS_INLINE void add_groups(const float* targets, const float* starts, const float* values,
                                  int64_t groups, float* grad) noexcept {
  const __m128 minus_zero = _mm_set1_ps(-0.0f);
  const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  for (int64_t g = 0; g < groups; ++g) {
    const int32_t first = index_at(starts, g);
    const __m128i in_group = _mm_cmpgt_epi32(_mm_set1_epi32(index_at(starts, g + 1) - first), lane);
    float* to = grad + index_at(targets, g);
    const __m128 v = _mm_blendv_ps(minus_zero, _mm_maskload_ps(values + first, in_group),
                                   _mm_castsi128_ps(in_group));
    __m128 sum = _mm_add_ss(_mm_load_ss(to), v);
    sum = _mm_add_ss(sum, _mm_movehdup_ps(v));
    sum = _mm_add_ss(sum, _mm_movehl_ps(v, v));
    sum = _mm_add_ss(sum, _mm_shuffle_ps(v, v, 3));
    _mm_store_ss(to, sum);
  }
}

#ifdef LOL_TARGET_AVX512
// grad[row_starts[e] + argcol[sources[e]]] += values[e], e ascending in [0, count): the same
// additions in the same order as scatter_nonzero's, with no branch that depends on the seeds.
// A branch on whether each seed's target is the one before's (two in three are: neighbouring
// windows share their maximum) is learnt by the CPU when the same frames come again, as in a
// benchmark that repeats one batch, and mispredicted on every change of run on new frames: the
// loss took 1.10-1.12x on eight batches cycled against eight copies of one.
// So the seeds are cut into groups of one to four consecutive seeds with one target, each group
// inside an aligned block of four: first, sixteen seeds at a time, their targets (a gather of
// argcol) and where each group starts; then the groups are added (add_groups).
// Overwrites sources with the groups' targets and row_starts with their starts.
__attribute__((noinline)) void add_listed(float* sources, float* row_starts, const float* values,
                                          int64_t count, const float* argcol,
                                          float* grad) noexcept {
  const __m512i lane = lane_indices();
  __m512i previous = _mm512_set1_epi32(-1);  // no target
  int64_t groups = 0;
  for (int64_t e = 0; e < count; e += 16) {
    const int64_t n = min_i64(16, count - e);
    const auto valid = static_cast<__mmask16>(n == 16 ? 0xffff : (1u << n) - 1);
    const __m512i source = load_lanes_epi32(valid, sources + e);
    const __m512i row_start = load_lanes_epi32(valid, row_starts + e);
    const __m512i target = _mm512_add_epi32(
        row_start, _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), valid, source, argcol, 4));
    // A group starts where the target changes, and at every fourth seed.
    const __m512i before = _mm512_alignr_epi32(target, previous, 15);
    const auto starts =
        static_cast<__mmask16>((_mm512_cmpneq_epi32_mask(target, before) | 0x1111) & valid);
    // Into row_starts[groups, groups + 16): groups <= e, so no slot still to be read.
    _mm512_storeu_si512(
        row_starts + groups,
        _mm512_maskz_compress_epi32(
            starts, _mm512_add_epi32(lane, _mm512_set1_epi32(static_cast<int32_t>(e)))));
    _mm512_storeu_si512(sources + groups, _mm512_maskz_compress_epi32(starts, target));
    groups += __builtin_popcount(starts);
    previous = target;
  }
  const auto end = static_cast<int32_t>(count);
  __builtin_memcpy(row_starts + groups, &end, sizeof end);
  add_groups(sources, row_starts, values, groups, grad);
}
#else  // AVX2: vectors of 8 floats, and no compress instruction
// For each 8-bit mask, the lanes it holds in order (the rest 0), and how many: compress by a
// permute, and a count without the popcnt instruction, which -mavx2 does not give.
struct CompressTable {
  alignas(32) int32_t lanes[256][8];
  uint8_t count[256];
};
constexpr CompressTable make_compress_table() {
  CompressTable t{};
  for (int m = 0; m < 256; ++m) {
    int k = 0;
    for (int l = 0; l < 8; ++l) {
      if (m >> l & 1) t.lanes[m][k++] = l;
    }
    t.count[m] = static_cast<uint8_t>(k);
  }
  return t;
}
inline constexpr CompressTable kCompress = make_compress_table();

// 0, 1, .. 7: each lane's index.
LOL_ALWAYS_INLINE __m256i lane_indices() noexcept {
  return _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
}
LOL_ALWAYS_INLINE __m256i lanes_below(int64_t n) noexcept {
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int32_t>(n)), lane_indices());
}
LOL_ALWAYS_INLINE __m256i compress_order(int mask) noexcept {
  return _mm256_load_si256(reinterpret_cast<const __m256i*>(kCompress.lanes[mask]));
}
// The lanes `lanes` of the 8 floats (or 32-bit integers) at p, 0 in the others: a plain load when
// `whole` (every lane wanted), as AVX-512's load_lanes (ops.inl).
LOL_ALWAYS_INLINE __m256 load_lanes(bool whole, __m256i lanes, const float* p) noexcept {
  return whole ? _mm256_loadu_ps(p) : _mm256_maskload_ps(p, lanes);
}
LOL_ALWAYS_INLINE __m256i load_lanes_epi32(bool whole, __m256i lanes, const float* p) noexcept {
  return whole ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p))
               : _mm256_maskload_epi32(reinterpret_cast<const int*>(p), lanes);
}

// AVX-512's add_listed (above) on 8-float vectors: the same groups, the same bits.
__attribute__((noinline)) void add_listed(float* sources, float* row_starts, const float* values,
                                          int64_t count, const float* argcol,
                                          float* grad) noexcept {
  const __m256i rotate = _mm256_setr_epi32(7, 0, 1, 2, 3, 4, 5, 6);
  __m256i last = _mm256_set1_epi32(-1);  // the last target so far, in every lane
  int64_t groups = 0;
  for (int64_t e = 0; e < count; e += 8) {
    const __m256i valid = lanes_below(min_i64(8, count - e));
    const bool whole = count - e >= 8;
    const __m256i source = load_lanes_epi32(whole, valid, sources + e);
    const __m256i row_start = load_lanes_epi32(whole, valid, row_starts + e);
    const __m256i target = _mm256_add_epi32(
        row_start,
        _mm256_mask_i32gather_epi32(_mm256_setzero_si256(), reinterpret_cast<const int*>(argcol),
                                    source, valid, 4));
    const __m256i before =
        _mm256_blend_epi32(_mm256_permutevar8x32_epi32(target, rotate), last, 0x01);
    const int same = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(target, before)));
    const int starts = ((~same & 0xff) | 0x11) & _mm256_movemask_ps(_mm256_castsi256_ps(valid));
    const __m256i order = compress_order(starts);
    _mm256_storeu_si256(
        reinterpret_cast<__m256i*>(row_starts + groups),
        _mm256_permutevar8x32_epi32(
            _mm256_add_epi32(lane_indices(), _mm256_set1_epi32(static_cast<int32_t>(e))), order));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(sources + groups),
                        _mm256_permutevar8x32_epi32(target, order));
    groups += kCompress.count[starts];
    last = _mm256_permutevar8x32_epi32(target, _mm256_set1_epi32(7));
  }
  const auto end = static_cast<int32_t>(count);
  __builtin_memcpy(row_starts + groups, &end, sizeof end);
  add_groups(sources, row_starts, values, groups, grad);
}
#endif

// What the loss's direct scatter on AVX-512 and AVX2 (accumulate_listed) may list of a plane's
// seeds, from the radius as dilate_backward_plane clips it. Up to kGatherMaxRadius the seeds are
// limited: `allowed` of them, the gather's limit, mean a gather instead. Beyond, they always
// scatter and the lists are added whenever they fill up.
struct ListingLimits {
  bool enabled;  // r > 0 and flat indices that fit the lists' int32
  bool limited;  // allowed <= h * w
  int64_t allowed;
  int64_t capacity;  // slots per list
};
inline ListingLimits listing_limits(int64_t h, int64_t w, int64_t radius) noexcept {
  const int64_t r = max_i64(min_i64(radius, w - 1), min_i64(radius, h - 1));
  const int64_t allowed =
      r > kGatherMaxRadius ? h * w + 1 : (2 * r + 1) * h * w / kDirectTapsPerSeed;
  return {r > 0 && h * w <= INT32_MAX, allowed <= h * w, allowed,
          dilate_backward_scratch(h, w, r) / 3};
}

// Whether a limited listing goes on to row i, with `listed` seeds listed from rows [0, i): while
// the count is under `allowed` and under twice the rate that would reach it (dense seeds, the
// gather's, would cost the lists' stores for nothing; such rows are only counted).
LOL_ALWAYS_INLINE bool keep_listing(const ListingLimits& limits, int64_t listed, int64_t i,
                                    int64_t h) noexcept {
  return listed < limits.allowed && !(i > 0 && listed * h > 2 * limits.allowed * i);
}

// Whether the lists have room for one more row's seeds (and a vector's store beyond them); when
// not, an unlimited listing adds them (accumulate_listed) or hands on (the loss terms).
LOL_ALWAYS_INLINE bool lists_take_a_row(const ListingLimits& limits, int64_t listed,
                                        int64_t w) noexcept {
  return listed + w + 16 <= limits.capacity;
}

// The three lists: for each nonzero seed kw + j (its row-window arg-max's slot in argcol), kw
// (where that arg-max's row starts in grad, the row of the seed's column-window arg-max times w)
// and the seed.
struct SeedLists {
  float* sources;
  float* row_starts;
  float* values;
  int64_t listed;
};
inline SeedLists seed_lists(float* slots, const ListingLimits& limits, int64_t listed) noexcept {
  return {slots, slots + limits.capacity, slots + 2 * limits.capacity, listed};
}

#ifdef LOL_TARGET_AVX512
// Lists the lanes `nonzero` of v, the seeds at columns j .. j + 15 of a row whose argrow is
// arg_row, by compress (no branch per lane). live: the lanes inside the row (nonzero's among
// them); argrow is read on those, and the compress keeps only nonzero's.
LOL_ALWAYS_INLINE void list_nonzero(SeedLists& lists, __m512 v, __mmask16 nonzero,
                                    const float* arg_row, int64_t j, int64_t w,
                                    __mmask16 live) noexcept {
  const __m512i lane = lane_indices();
  const __m512i kw = _mm512_mullo_epi32(load_lanes_epi32(live, arg_row + j),
                                        _mm512_set1_epi32(static_cast<int32_t>(w)));
  const __m512i column = _mm512_add_epi32(lane, _mm512_set1_epi32(static_cast<int32_t>(j)));
  const int64_t at = lists.listed;
  _mm512_storeu_si512(lists.sources + at,
                      _mm512_maskz_compress_epi32(nonzero, _mm512_add_epi32(kw, column)));
  _mm512_storeu_si512(lists.row_starts + at, _mm512_maskz_compress_epi32(nonzero, kw));
  _mm512_storeu_ps(lists.values + at, _mm512_maskz_compress_ps(nonzero, v));
  lists.listed = at + __builtin_popcount(nonzero);
}
#else
// The same on AVX2: the seeds at columns j .. j + 7, `live` the lanes inside the row (whole: all
// of them).
LOL_ALWAYS_INLINE void list_nonzero(SeedLists& lists, __m256 v, int nonzero, const float* arg_row,
                                    int64_t j, int64_t w, __m256i live, bool whole) noexcept {
  const __m256i order = compress_order(nonzero);
  const __m256i kw = _mm256_mullo_epi32(load_lanes_epi32(whole, live, arg_row + j),
                                        _mm256_set1_epi32(static_cast<int32_t>(w)));
  const __m256i column =
      _mm256_add_epi32(lane_indices(), _mm256_set1_epi32(static_cast<int32_t>(j)));
  const int64_t at = lists.listed;
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(lists.sources + at),
                      _mm256_permutevar8x32_epi32(_mm256_add_epi32(kw, column), order));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(lists.row_starts + at),
                      _mm256_permutevar8x32_epi32(kw, order));
  _mm256_storeu_ps(lists.values + at, _mm256_permutevar8x32_ps(v, order));
  lists.listed = at + kCompress.count[nonzero];
}
#endif

// The loss's direct scatter on AVX-512 and AVX2: grad[arg-max] += seed for the nonzero seeds in
// row-major order, the same adds in the same order as scatter_nonzero's, so the same bits, in two
// steps. First each vector's nonzero seeds are listed by compress (list_nonzero; on AVX2 a
// permute from a table). Then they are added from the lists in groups of seeds with one arg-max
// (add_listed). scatter_nonzero branches on each vector's lanes, and each seed loads the pixel the
// one before has just stored: the lists took the loss at (32, 3, 64, 64), r = 4, to 0.94x on
// AVX-512, and on AVX2 to 0.95-0.98x on new frames (benchmarks/performance_notes.md).
// Rows [0, first_row) were listed already, `listed` seeds into the lists in slots (the loss's
// terms list them as they make them, loss_kernels.inl), under the same rules.
// The listing also counts: when limited, false (and nothing written) when at least `allowed`
// seeds are nonzero, the caller's limit for the gather. Otherwise the seeds scatter whatever
// their count.
// slots: 3 * limits.capacity floats.
inline bool accumulate_listed(const float* argcol, const float* argrow, const float* seed,
                              int64_t h, int64_t w, const ListingLimits& limits, int64_t first_row,
                              int64_t listed, float* grad, float* slots) noexcept {
  SeedLists lists = seed_lists(slots, limits, listed);
#ifdef LOL_TARGET_AVX512
  const int64_t tail = w % 16;
  const auto tail_lanes = static_cast<__mmask16>((1u << tail) - 1);
  auto list_row = [&](int64_t i) LOL_INLINE_LAMBDA {
    const float* row_seeds = seed + i * w;
    const float* arg_row = argrow + i * w;
    auto list = [&](int64_t j, __mmask16 live) LOL_INLINE_LAMBDA {
      const __m512 v = load_lanes(_mm512_setzero_ps(), live, row_seeds + j);
      const __mmask16 nonzero = _mm512_mask_cmpneq_ps_mask(live, v, _mm512_setzero_ps());
      if (nonzero == 0) return;  // most vectors: the seeds lie near prev's edges
      list_nonzero(lists, v, nonzero, arg_row, j, w, live);
    };
    int64_t j = 0;
    for (; j + 16 <= w; j += 16)
      list(j, 0xffff);
    if (tail) list(j, tail_lanes);
  };
#else
  const int64_t tail = w % 8;
  auto list_row = [&](int64_t i) LOL_INLINE_LAMBDA {
    const float* row_seeds = seed + i * w;
    const float* arg_row = argrow + i * w;
    auto list = [&](int64_t j, __m256i live, bool whole) LOL_INLINE_LAMBDA {
      const __m256 v = load_lanes(whole, live, row_seeds + j);
      // Unordered: NaN counts as nonzero, as on AVX-512.
      const int nonzero = _mm256_movemask_ps(_mm256_and_ps(
          _mm256_cmp_ps(v, _mm256_setzero_ps(), _CMP_NEQ_UQ), _mm256_castsi256_ps(live)));
      if (nonzero == 0) return;  // most vectors: the seeds lie near prev's edges
      list_nonzero(lists, v, nonzero, arg_row, j, w, live, whole);
    };
    int64_t j = 0;
    for (; j + 8 <= w; j += 8)
      list(j, _mm256_set1_epi32(-1), true);
    if (tail) list(j, lanes_below(tail), false);
  };
#endif
  auto add = [&] {
    add_listed(lists.sources, lists.row_starts, lists.values, lists.listed, argcol, grad);
  };
  if (!limits.limited) {
    for (int64_t i = first_row; i < h; ++i) {
      if (!lists_take_a_row(limits, lists.listed, w)) {
        add();
        lists.listed = 0;
      }
      list_row(i);
    }
  } else {
    // If the plane turns out sparse after all, the rows only counted are listed in a second
    // pass. The decision is the count's.
    int64_t i = first_row;
    for (; i < h && keep_listing(limits, lists.listed, i, h); ++i)
      list_row(i);
    if (lists.listed >= limits.allowed) return false;
    int64_t counted = lists.listed;
    for (int64_t k = i; k < h && counted < limits.allowed; ++k)
      counted += nonzero_in_row(seed + k * w, w);
    if (counted >= limits.allowed) return false;
    for (; i < h; ++i)
      list_row(i);
  }
  add();
  return true;
}
#endif

inline void dilate_backward_plane(const float* argcol, const float* argrow, const float* seed,
                                  int64_t h, int64_t w, int64_t radius, float* grad,
                                  bool accumulate, float* scratch,
                                  [[maybe_unused]] const SeedListing* listing) noexcept {
  const int64_t rh = min_i64(radius, w - 1);
  const int64_t rv = min_i64(radius, h - 1);
  float* tg = scratch;  // h * w
  // Two of each pad, filled a row ahead (the gather's loads straddle the copies' stores).
  constexpr int64_t kPad = 2 * kDirectMaxRadius;
  float* index_pads[2] = {tg + h * w, tg + h * w + (w + kPad)};  // argcol's row, padded with -1
  float* value_pads[2] = {tg + h * w + 2 * (w + kPad), tg + h * w + 3 * (w + kPad)};  // tg's, 0
  float* sums = tg + h * w + 4 * (w + kPad);  // w: one row of routed sums

  const int64_t r = max_i64(rh, rv);  // r = 0 copies: no gather, nothing to count
  bool listed_dense = false;
#if defined(LOL_TARGET_AVX512) || defined(LOL_TARGET_AVX2)
  const ListingLimits limits = listing_limits(h, w, radius);
  if (accumulate && limits.enabled) {
    // What the loss's terms listed already (none when listing is null): the same lists in the
    // same scratch.
    const int64_t first_row = listing ? listing->rows : 0;
    const int64_t listed = listing ? listing->listed : 0;
    if (accumulate_listed(argcol, argrow, seed, h, w, limits, first_row, listed, grad, scratch)) {
      return;
    }
    listed_dense = true;  // counted: at least `allowed` nonzero
  }
#endif
  // The seeds are counted only where the count decides something: up to kGatherMaxRadius, and
  // on the scalar target (which never gathers) only for the direct scatter.
  const bool count_seeds = r > 0 && r <= kGatherMaxRadius && (accumulate || kGatherAtAll);
  const bool sparse =
      !listed_dense &&
      (r > kGatherMaxRadius ||
       (count_seeds &&
        seeds_sparse(seed, h, w, r, accumulate ? kDirectTapsPerSeed : kScatterTapsPerSeed)));
  if (accumulate && sparse) {
    // Each nonzero seed straight into grad at its arg-max, the seeds in row-major order: no
    // partial sums to clear, fill and read back. Its own order of sums (documented in
    // kernel_table.hpp), decided and taken alike on every target.
    for (int64_t i = 0; i < h; ++i) {
      const float* arg_row = argrow + i * w;
      scatter_nonzero(seed + i * w, w, [grad, arg_row, argcol, w](int64_t l) -> float& {
        const int64_t k = index_at(arg_row, l);
        return grad[k * w + index_at(argcol, k * w + l)];
      });
    }
    return;
  }
  const bool gather = kGatherAtAll && r > 0 && r <= kGatherMaxRadius && !sparse;
  const bool gather_vertical = gather && rv > 0;
  const bool gather_horizontal = gather && rh > 0 && w <= kFloatIndexLimit;

  // Column pass's adjoint: seed -> tg.
  if (rv == 0) {
    for_each_lane(h * w, [&](auto ops, int64_t p) {
      using O = decltype(ops);
      O::store(tg + p, O::set(0.0f) + O::load(seed + p));  // from +0, like every other sum
    });
  } else if (gather_vertical) {
    // kBlock output rows at a time share the rows they gather from: each row of argrow and seed
    // is loaded once per block, not once per output row. A row outside an output's window never
    // names it, so every output may look at every row of the block's span (adding +0).
    constexpr int64_t kBlock = 4;
    for (int64_t k0 = 0; k0 < h; k0 += kBlock) {
      const int64_t lo = max_i64(k0 - rv, 0), hi = min_i64(k0 + kBlock - 1 + rv, h - 1);
      const float* arg_first = argrow + lo * w;
      const float* seed_first = seed + lo * w;
      if (k0 + kBlock <= h) {
        with_taps(hi - lo + 1, [&](auto taps) LOL_INLINE_LAMBDA {
          for_each_lane_overlap(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
            using O = decltype(ops);
            typename O::F total[kBlock], mine[kBlock];
            for (int64_t m = 0; m < kBlock; ++m) {
              total[m] = O::set(0.0f);
              mine[m] = O::set(index_bits(k0 + m));
            }
            for (int64_t i = 0; i < decltype(taps)::value; ++i) {
              const auto arg = O::load(arg_first + i * w + j);
              const auto value = O::load(seed_first + i * w + j);
              for (int64_t m = 0; m < kBlock; ++m)
                total[m] = O::add_where_index_equal(total[m], arg, mine[m], value);
            }
            for (int64_t m = 0; m < kBlock; ++m)
              O::store(tg + (k0 + m) * w + j, total[m]);
          });
        });
        continue;
      }
      for (int64_t k = k0; k < h; ++k) {  // the last rows, one at a time
        for_each_lane_overlap(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
          using O = decltype(ops);
          auto total = O::set(0.0f);
          const auto mine = O::set(index_bits(k));
          for (int64_t i = 0; i <= hi - lo; ++i) {
            total = O::add_where_index_equal(total, O::load(arg_first + i * w + j), mine,
                                             O::load(seed_first + i * w + j));
          }
          O::store(tg + k * w + j, total);
        });
      }
    }
  } else {
    fill_floats(0.0f, h * w, tg);
    for (int64_t i = 0; i < h; ++i) {
      const float* arg_row = argrow + i * w;
      scatter_nonzero(seed + i * w, w, [tg, arg_row, w](int64_t l) -> float& {
        return tg[index_at(arg_row, l) * w + l];
      });
    }
  }

  // Row pass's adjoint: tg -> grad, one row at a time.
  auto fill_pads = [&](int64_t k) {
    if (!gather_horizontal || k >= h) return;
    float* index_pad = index_pads[k & 1];
    float* value_pad = value_pads[k & 1];
    for (int64_t d = 0; d < rh; ++d) {
      index_pad[d] = index_pad[rh + w + d] = index_bits(-1);
      value_pad[d] = value_pad[rh + w + d] = 0.0f;
    }
    copy_floats(argcol + k * w, w, index_pad + rh);
    copy_floats(tg + k * w, w, value_pad + rh);
  };
  fill_pads(0);
  for (int64_t k = 0; k < h; ++k) {
    const float* tg_row = tg + k * w;
    const float* col_row = argcol + k * w;
    float* out = grad + k * w;
    if (rh == 0) {
      copy_floats(tg_row, w, sums);
    } else if (gather_horizontal) {
      fill_pads(k + 1);
      const float* index_pad = index_pads[k & 1];
      const float* value_pad = value_pads[k & 1];
      with_taps(2 * rh + 1, [&](auto taps) LOL_INLINE_LAMBDA {
        for_each_lane_group_overlap(w, [&](auto ops, int64_t c, auto lanes) LOL_INLINE_LAMBDA {
          using O = decltype(ops);
          constexpr int64_t kLanes = decltype(lanes)::value;
          typename O::F total[kLanes], mine[kLanes];
          for (int64_t u = 0; u < kLanes; ++u) {
            total[u] = O::set(0.0f);
            mine[u] = O::to_index_bits(O::iota() + O::set(static_cast<float>(c + u * O::width)));
          }
          for (int64_t d = 0; d < decltype(taps)::value; ++d) {
            for (int64_t u = 0; u < kLanes; ++u) {
              const int64_t at = c + u * O::width + d;
              total[u] = O::add_where_index_equal(total[u], O::load(index_pad + at), mine[u],
                                                  O::load(value_pad + at));
            }
          }
          for (int64_t u = 0; u < kLanes; ++u)
            O::store(sums + c + u * O::width, total[u]);
        });
      });
    } else {
      fill_floats(0.0f, w, sums);
      scatter_nonzero(tg_row, w,
                      [sums, col_row](int64_t l) -> float& { return sums[index_at(col_row, l)]; });
    }
    if (accumulate) {
      for_each_lane(w, [&](auto ops, int64_t c) LOL_INLINE_LAMBDA {
        using O = decltype(ops);
        O::store(out + c, O::load(out + c) + O::load(sums + c));
      });
    } else {
      copy_floats(sums, w, out);
    }
  }
}
