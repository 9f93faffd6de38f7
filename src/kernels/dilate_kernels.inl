// Kernels of the grey-scale dilation Dilate_r (lol/dilate.hpp). Included by target_impl.inl
// inside a per-target namespace.
//
// The square window is separable: a horizontal pass (row maxima) then a vertical pass (maxima of
// those over rows). Taking the first row that reaches the maximum, and within it the first
// column, gives the lexicographically smallest (row, column) of the 2-D window: the tie rule.
// Each pass scans the window directly for r <= kDirectMaxRadius, and otherwise uses van Herk /
// Gil-Werman: blocks of k = 2r + 1 with a running maximum forward (g) and backward (h), so any
// clipped window [a, b] is max(h[a], g[b]) and the cost does not depend on r. Van Herk runs
// vectorised along rows; the row pass does it on the transposed plane.
//
// Comparisons are strict (v > best) going forward and non-strict (v >= best) going backward, so
// that among equal values the smallest index wins.

constexpr float kMinusInf = -__builtin_inff();

// Rows here are short (a 64-wide plane is 4 AVX-512 vectors): a vector loop beats a memcpy call.
inline void copy_floats(const float* from, int64_t count, float* to) noexcept {
  for_each_lane(count, [&](auto ops, int64_t j) {
    using O = decltype(ops);
    O::store(to + j, O::load(from + j));
  });
}
inline void fill_floats(float value, int64_t count, float* to) noexcept {
  for_each_lane(
      count, [&](auto ops, int64_t j) { decltype(ops)::store(to + j, decltype(ops)::set(value)); });
}

// Calls body(std::integral_constant<int64_t, N>{}) with N = n, 1 <= n <= 2 kDirectMaxRadius + 1:
// the direct window scans get a compile-time length, so that they unroll into straight-line code
// the CPU can overlap across pixels.
template <int64_t N = 1, class Body>
LOL_ALWAYS_INLINE void with_taps(int64_t n, Body&& body) noexcept {
  if constexpr (N <= 2 * kDirectMaxRadius + 1) {
    if (n == N) return body(std::integral_constant<int64_t, N>{});
    with_taps<N + 1>(n, body);
  }
}

// Arg-max columns are tracked as floats in the vectorised row pass: exact below 2^24.
constexpr int64_t kFloatIndexLimit = int64_t{1} << 24;

// Row pass, direct: out[j] = max row[max(0, j-r) .. min(w-1, j+r)], 1 <= r <= kDirectMaxRadius.
// pad holds w + 2r floats. O::max(v, best) is v > best ? v : best: the earlier column wins ties.
inline void dilate_row_direct(const float* row, int64_t w, int64_t r, float* out, float* argcol,
                              float* pad) noexcept {
  for (int64_t k = 0; k < r; ++k)
    pad[k] = pad[r + w + k] = kMinusInf;
  copy_floats(row, w, pad + r);
  const int64_t span = 2 * r;
  if (!argcol) {
    with_taps(span + 1, [&](auto taps) LOL_INLINE_LAMBDA {
      for_each_lane_group(w, [&](auto ops, int64_t j, auto lanes) LOL_INLINE_LAMBDA {
        using O = decltype(ops);
        constexpr int64_t kLanes = decltype(lanes)::value;
        typename O::F best[kLanes];
        for (int64_t u = 0; u < kLanes; ++u)
          best[u] = O::load(pad + j + u * O::width);
        for (int64_t k = 1; k < decltype(taps)::value; ++k) {
          for (int64_t u = 0; u < kLanes; ++u)
            best[u] = O::max(O::load(pad + j + u * O::width + k), best[u]);
        }
        for (int64_t u = 0; u < kLanes; ++u)
          O::store(out + j + u * O::width, best[u]);
      });
    });
    return;
  }
  if (w > kFloatIndexLimit) {
    // Too wide for float columns: the same scan on integers, one pixel at a time.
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
    return;
  }
  with_taps(span + 1, [&](auto taps) LOL_INLINE_LAMBDA {
    for_each_lane_group(w, [&](auto ops, int64_t j, auto lanes) LOL_INLINE_LAMBDA {
      using O = decltype(ops);
      constexpr int64_t kLanes = decltype(lanes)::value;
      typename O::F best[kLanes], offset[kLanes];
      for (int64_t u = 0; u < kLanes; ++u) {
        best[u] = O::load(pad + j + u * O::width);
        offset[u] = O::set(0.0f);
      }
      for (int64_t k = 1; k < decltype(taps)::value; ++k) {
        for (int64_t u = 0; u < kLanes; ++u) {
          const auto v = O::load(pad + j + u * O::width + k);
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
  });
}

// Column pass, direct, 1 <= r <= kDirectMaxRadius: out[i] = max t[max(0, i-r) .. min(h-1, i+r)].
inline void dilate_columns_direct(const float* t, int64_t h, int64_t w, int64_t r, float* out,
                                  float* argrow) noexcept {
  const bool want_index = argrow != nullptr;
  for (int64_t i = 0; i < h; ++i) {
    const int64_t lo = max_i64(i - r, 0), hi = min_i64(i + r, h - 1);
    const float* first = t + lo * w;
    with_taps(hi - lo + 1, [&](auto taps) LOL_INLINE_LAMBDA {
      constexpr int64_t kTaps = decltype(taps)::value;
      if (!want_index) {
        for_each_lane_group(w, [&](auto ops, int64_t j, auto lanes) LOL_INLINE_LAMBDA {
          using O = decltype(ops);
          constexpr int64_t kLanes = decltype(lanes)::value;
          typename O::F best[kLanes];
          for (int64_t u = 0; u < kLanes; ++u)
            best[u] = O::load(first + j + u * O::width);
          for (int64_t k = 1; k < kTaps; ++k) {
            for (int64_t u = 0; u < kLanes; ++u)
              best[u] = O::max(O::load(first + k * w + j + u * O::width), best[u]);
          }
          for (int64_t u = 0; u < kLanes; ++u)
            O::store(out + i * w + j + u * O::width, best[u]);
        });
        return;
      }
      for_each_lane_group(w, [&](auto ops, int64_t j, auto lanes) LOL_INLINE_LAMBDA {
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
            best[u] = O::select(greater, v, best[u]);
            index[u] = O::select(greater, row_index, index[u]);
          }
        }
        for (int64_t u = 0; u < kLanes; ++u) {
          O::store(out + i * w + j + u * O::width, best[u]);
          O::store(argrow + i * w + j + u * O::width, index[u]);
        }
      });
    });
  }
}

// Column pass, van Herk / Gil-Werman, any r >= 1; vectorised along the rows. The window of output
// row i ends in the block of b = min(i + r, H - 1) and starts in that block or the one before, so
// blocks are made one at a time and the rows they complete written right away: g, h, gi, hi hold
// two blocks each (van_herk_rows(height, r) * w floats), not the plane, and stay in cache.
inline int64_t van_herk_rows(int64_t height, int64_t r) noexcept {
  return 2 * min_i64(2 * r + 1, height);
}

// t, out and argrow are `w` columns of rows `stride` floats apart: callers run strips of a wider
// plane, so that the ring buffers stay in L1.
inline void dilate_columns_van_herk(const float* t, int64_t height, int64_t w, int64_t stride,
                                    int64_t r, float* out, float* argrow, float* g, float* h,
                                    float* gi, float* hi) noexcept {
  const int64_t k = 2 * r + 1;
  const int64_t block_rows = min_i64(k, height);
  const int64_t blocks = (height + k - 1) / k;
  const bool want_index = argrow != nullptr;
  // Row `row` of block `block` in a two-block ring buffer: block m lives in slot m % 2. (No
  // division per row: with a strip one vector wide, it would cost more than the row.)
  auto at = [&](float* base, int64_t row, int64_t block) {
    return base + ((block & 1) * block_rows + (row - block * k)) * w;
  };
  for (int64_t m = 0; m < blocks; ++m) {
    const int64_t start = m * k, end = min_i64(start + k, height) - 1;
    copy_floats(t + start * stride, w, at(g, start, m));
    copy_floats(t + end * stride, w, at(h, end, m));
    if (want_index) {
      fill_floats(index_bits(start), w, at(gi, start, m));
      fill_floats(index_bits(end), w, at(hi, end, m));
    }
    // Forward running maxima update on v > before, backward ones on v >= after: among equal
    // values the smallest row wins. O::max(v, before) is v > before ? v : before, and
    // O::max(after, v) is v when v >= after (they differ only for NaN, whose results are
    // unspecified).
    for (int64_t i = start + 1; i <= end; ++i) {
      const float *g_before = at(g, i - 1, m), *gi_before = at(gi, i - 1, m);
      float *g_row = at(g, i, m), *gi_row = at(gi, i, m);
      const float* t_row = t + i * stride;
      if (!want_index) {
        for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
          using O = decltype(ops);
          O::store(g_row + j, O::max(O::load(t_row + j), O::load(g_before + j)));
        });
        continue;
      }
      for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
        using O = decltype(ops);
        const auto v = O::load(t_row + j), before = O::load(g_before + j);
        const auto greater = v > before;
        O::store(g_row + j, O::select(greater, v, before));
        O::store(gi_row + j, O::select(greater, O::set(index_bits(i)), O::load(gi_before + j)));
      });
    }
    for (int64_t i = end - 1; i >= start; --i) {
      const float *h_after = at(h, i + 1, m), *hi_after = at(hi, i + 1, m);
      float *h_row = at(h, i, m), *hi_row = at(hi, i, m);
      const float* t_row = t + i * stride;
      if (!want_index) {
        for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
          using O = decltype(ops);
          O::store(h_row + j, O::max(O::load(h_after + j), O::load(t_row + j)));
        });
        continue;
      }
      for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
        using O = decltype(ops);
        const auto v = O::load(t_row + j), after = O::load(h_after + j);
        const auto at_least = v >= after;
        O::store(h_row + j, O::select(at_least, v, after));
        O::store(hi_row + j, O::select(at_least, O::set(index_bits(i)), O::load(hi_after + j)));
      });
    }
    // The rows whose window ends in this block.
    const int64_t first = max_i64(start - r, 0);
    const int64_t last = m + 1 == blocks ? height - 1 : end - r;
    for (int64_t i = first; i <= last; ++i) {
      const int64_t a = max_i64(i - r, 0), b = min_i64(i + r, height - 1);
      float* out_row = out + i * stride;
      float* arg_row = want_index ? argrow + i * stride : nullptr;
      // b is in this block; a in it or in the one before.
      if (a >= start) {
        // One block: [a, b] is g[b] when a starts the block, else h[a] (then b ends the plane).
        const bool from_start = a == start;
        copy_floats(from_start ? at(g, b, m) : at(h, a, m), w, out_row);
        if (arg_row) copy_floats(from_start ? at(gi, b, m) : at(hi, a, m), w, arg_row);
        continue;
      }
      const float *h_a = at(h, a, m - 1), *g_b = at(g, b, m), *hi_a = at(hi, a, m - 1),
                  *gi_b = at(gi, b, m);
      if (!arg_row) {
        for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
          using O = decltype(ops);
          // h covers the smaller indices: it wins ties.
          O::store(out_row + j, O::max(O::load(g_b + j), O::load(h_a + j)));
        });
        continue;
      }
      for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
        using O = decltype(ops);
        const auto hv = O::load(h_a + j), gv = O::load(g_b + j);
        const auto take_h = hv >= gv;  // h covers the smaller indices: it wins ties
        O::store(out_row + j, O::select(take_h, hv, gv));
        O::store(arg_row + j, O::select(take_h, O::load(hi_a + j), O::load(gi_b + j)));
      });
    }
  }
}

// Van Herk / Gil-Werman without indices: out[i] = max t[max(0, i - r) .. min(n - 1, i + r)] for
// the n rows of a strip (rows `stride` apart in t, `out_stride` in out), vectorised across its
// columns.
// Padded with -inf, p[j] = t[j - r], the window of output i is p[i .. i + 2r]: it ends in the
// block of k = 2r + 1 after the one it starts in (or fills its block), so
//   out[i] = max(S[i], G[i + 2r]),
// S the running maximum backward to the end of i's block, G forward from the start of the next.
// One sweep of a block runs G over it (with the previous block's S, from memory) and S over it
// backward (into the other buffer, for the next sweep): two independent chains in registers, per
// pixel two loads of t, a load and a store of S, a store of out, three max.
//
// Ties: O::max(a, b) is a > b ? a : b, so G keeps its earlier value, S takes the earlier row, and
// the combination takes S (the earlier rows): the first row among equal values wins, the same
// bits as the direct scan (they would differ for -0 and +0 otherwise).
//
// This runs `Group` vectors of O side by side (independent chains); suffix holds
// 2 min(k, n) rows of Group * O::width floats.
template <class O, int64_t Group>
inline void van_herk_values_group(const float* t, int64_t n, int64_t stride, int64_t r, float* out,
                                  int64_t out_stride, float* suffix) noexcept {
  using F = typename O::F;
  constexpr int64_t kWidth = Group * O::width;
  const int64_t k = 2 * r + 1;
  const int64_t block_rows = min_i64(k, n);
  float* buffers[2] = {suffix, suffix + block_rows * kWidth};
  auto real = [&](int64_t j) { return j >= r && j < r + n; };
  auto row = [&](int64_t j) { return t + (j - r) * stride; };
  F s[Group], g[Group];
  // Block 0's S, backward (only its rows q < n are ever read).
  for (int64_t c = 0; c < Group; ++c)
    s[c] = g[c] = O::set(kMinusInf);
  for (int64_t q = k - 1; q >= 0; --q) {
    if (real(q)) {
      for (int64_t c = 0; c < Group; ++c)
        s[c] = O::max(s[c], O::load(row(q) + c * O::width));
    }
    if (q < n) {
      for (int64_t c = 0; c < Group; ++c)
        O::store(buffers[0] + q * kWidth + c * O::width, s[c]);
    }
  }
  for (int64_t c = 0; c < Group; ++c)
    O::store(out + c * O::width, s[c]);  // output 0 fills block 0: S alone
  for (int64_t start = 0, b = 0; start + 1 < n; start += k, ++b) {
    const float* s_this = buffers[b & 1];
    float* s_next = buffers[(b + 1) & 1];
    const int64_t next = start + k;  // the block G runs over, whose S is made for the next sweep
    const bool next_has_outputs = next < n;
    if (next + k <= n) {
      // The next block lies inside the plane: every row is real and every output exists.
      const float* p = row(next);
      for (int64_t c = 0; c < Group; ++c) {
        g[c] = O::load(p + c * O::width);
        s[c] = O::load(row(next + k - 1) + c * O::width);
        O::store(s_next + (k - 1) * kWidth + c * O::width, s[c]);
        O::store(out + (start + 1) * out_stride + c * O::width,
                 O::max(g[c], O::load(s_this + kWidth + c * O::width)));
      }
      for (int64_t q = 1; q + 1 < k; ++q) {
        const float* p_forward = row(next + q);
        const float* p_backward = row(next + k - 1 - q);
        const float* s_row = s_this + (q + 1) * kWidth;
        float* s_back = s_next + (k - 1 - q) * kWidth;
        float* o = out + (start + q + 1) * out_stride;
        for (int64_t c = 0; c < Group; ++c) {
          g[c] = O::max(O::load(p_forward + c * O::width), g[c]);
          O::store(o + c * O::width, O::max(g[c], O::load(s_row + c * O::width)));
          s[c] = O::max(s[c], O::load(p_backward + c * O::width));
          O::store(s_back + c * O::width, s[c]);
        }
      }
      const float* p_first = row(next);
      for (int64_t c = 0; c < Group; ++c) {
        s[c] = O::max(s[c], O::load(p_first + c * O::width));
        O::store(s_next + c * O::width, s[c]);
        O::store(out + next * out_stride + c * O::width, s[c]);  // output `next` fills its block
      }
      continue;
    }
    for (int64_t c = 0; c < Group; ++c)
      s[c] = O::set(kMinusInf);
    for (int64_t q = 0; q < k; ++q) {
      // G at p[next + q], for output start + q + 1.
      const int64_t i = start + q + 1;
      if (q + 1 < k && i < n) {
        const int64_t j = next + q;
        if (real(j)) {
          const float* p = row(j);
          for (int64_t c = 0; c < Group; ++c) {
            const F v = O::load(p + c * O::width);
            g[c] = q == 0 ? v : O::max(v, g[c]);
          }
        } else if (q == 0) {
          for (int64_t c = 0; c < Group; ++c)
            g[c] = O::set(kMinusInf);
        }
        const float* s_row = s_this + (q + 1) * kWidth;
        float* o = out + i * out_stride;
        for (int64_t c = 0; c < Group; ++c)
          O::store(o + c * O::width, O::max(g[c], O::load(s_row + c * O::width)));
      } else if (!next_has_outputs) {
        break;
      }
      // S of the next block at its row k - 1 - q.
      if (next_has_outputs) {
        const int64_t q_back = k - 1 - q, j = next + q_back;
        if (real(j)) {
          const float* p = row(j);
          for (int64_t c = 0; c < Group; ++c)
            s[c] = O::max(s[c], O::load(p + c * O::width));
        }
        if (next + q_back < n) {
          for (int64_t c = 0; c < Group; ++c)
            O::store(s_next + q_back * kWidth + c * O::width, s[c]);
        }
      }
    }
    if (next_has_outputs) {
      for (int64_t c = 0; c < Group; ++c)
        O::store(out + next * out_stride + c * O::width, s[c]);  // output `next` fills its block
    }
  }
}

static_assert(4 * V::width <= kVanHerkGroupFloats, "van_herk_values' groups fit its scratch");

// van_herk_values_group over the w columns of a strip: four vectors at a time, then one, then
// single lanes. suffix: 2 min(2r + 1, n) kVanHerkGroupFloats floats.
inline void van_herk_values(const float* t, int64_t n, int64_t w, int64_t stride, int64_t r,
                            float* out, int64_t out_stride, float* suffix) noexcept {
  int64_t c = 0;
  if constexpr (V::width > 1) {
    for (; c + 4 * V::width <= w; c += 4 * V::width)
      van_herk_values_group<V, 4>(t + c, n, stride, r, out + c, out_stride, suffix);
    for (; c + V::width <= w; c += V::width)
      van_herk_values_group<V, 1>(t + c, n, stride, r, out + c, out_stride, suffix);
  }
  for (; c + 4 <= w; c += 4)
    van_herk_values_group<ScalarOps, 4>(t + c, n, stride, r, out + c, out_stride, suffix);
  for (; c < w; ++c)
    van_herk_values_group<ScalarOps, 1>(t + c, n, stride, r, out + c, out_stride, suffix);
}

inline void dilate_plane(const float* a, int64_t h, int64_t w, int64_t radius, float* out,
                         float* argcol, float* argrow, float* scratch) noexcept {
  const int64_t rh = min_i64(radius, w - 1);  // a window of r >= w - 1 already spans the row
  const int64_t rv = min_i64(radius, h - 1);
  const bool want_index = argcol != nullptr;
  const int64_t direct_max = want_index ? kDirectMaxRadius : direct_max_radius_values(w);
  // The row maxima, h rows of w. When both passes are the value-only van Herk they are padded to
  // t_stride: with a power-of-two width, rows a multiple of 4 KB apart share an L1 set, which the
  // transposed stores and the column pass's reads then thrash.
  const bool values_van_herk = !want_index && rh > direct_max && rv > direct_max;
  const int64_t t_stride = values_van_herk ? w + kVanHerkRowPad : w;
  float* t = scratch;
  float* rows = t + h * w + h * kVanHerkRowPad;
  float* rings = rows + 6 * w + 2 * kDirectMaxRadius;  // van Herk's buffers
  // Row pass.
  if (rh == 0) {
    copy_floats(a, h * w, t);
    if (want_index) {
      for (int64_t i = 0; i < h; ++i) {
        for (int64_t j = 0; j < w; ++j)
          argcol[i * w + j] = index_bits(j);
      }
    }
  } else if (rh <= direct_max) {
    for (int64_t i = 0; i < h; ++i)
      dilate_row_direct(a + i * w, w, rh, t + i * w, want_index ? argcol + i * w : nullptr, rows);
  } else {
    // The row pass is the column pass of the transposed plane, a strip of kVanHerkRowStrip rows
    // at a time: van Herk vectorised along what were the columns, its smallest-row tie rule the
    // smallest column here.
    const int64_t kStrip = want_index ? kVanHerkRowStrip : kVanHerkValuesStrip;
    for (int64_t i0 = 0; i0 < h; i0 += kStrip) {
      const int64_t strip = min_i64(kStrip, h - i0);
      if (want_index) {
        const int64_t ring = van_herk_rows(w, rh) * kStrip;
        float* a_t = rings + 4 * ring;  // each w x strip
        float* t_t = a_t + kStrip * w;
        float* index_t = t_t + kStrip * w;
        transpose(a + i0 * w, strip, w, w, a_t, strip);
        dilate_columns_van_herk(a_t, w, strip, strip, rh, t_t, index_t, rings, rings + ring,
                                rings + 2 * ring, rings + 3 * ring);
        transpose(t_t, w, strip, strip, t + i0 * w, w);
        transpose(index_t, w, strip, strip, argcol + i0 * w, w);
      } else {
        float* a_t = rings;  // each w x kStrip
        float* t_t = a_t + kStrip * w;
        transpose(a + i0 * w, strip, w, w, a_t, kStrip);
        van_herk_values(a_t, w, strip, kStrip, rh, t_t, kStrip, t_t + kStrip * w);
        transpose(t_t, w, strip, kStrip, t + i0 * t_stride, t_stride);
      }
    }
  }
  // Column pass.
  if (rv == 0) {
    copy_floats(t, h * w, out);
    if (want_index) {
      for (int64_t i = 0; i < h; ++i)
        fill_floats(index_bits(i), w, argrow + i * w);
    }
  } else if (rv <= direct_max) {
    dilate_columns_direct(t, h, w, rv, out, argrow);
  } else if (want_index) {
    // Whole rows: they stream through the cache in order (strips of columns would read rows a
    // page apart, which the prefetchers do not follow), and the ring buffers fit in L2.
    const int64_t ring = van_herk_rows(h, rv) * w;
    dilate_columns_van_herk(t, h, w, w, rv, out, argrow, rings, rings + ring, rings + 2 * ring,
                            rings + 3 * ring);
  } else {
    van_herk_values(t, h, w, t_stride, rv, out, w, rings);
  }
}

// The vector-Jacobian product of dilate_plane, from its arg-max indices: grad = routed, or
// grad += routed when accumulate. It undoes the two passes in reverse: each seed goes to the row
// of its column-window arg-max (tg, the row maxima's gradient), then each of those to the column
// of its row-window arg-max. Sums run in a fixed order, from +0:
//   tg[k][j]   = sum over i ascending with argrow[i][j] = k of seed[i][j]
//   grad[k][c] = sum over j ascending with argcol[k][j] = c of tg[k][j]
// For r <= kGatherMaxRadius each pass gathers, vectorised: output k looks at the 2r + 1 inputs
// that could have picked it. Beyond, it scatters one pixel at a time in the same order.
inline void dilate_backward_plane(const float* argcol, const float* argrow, const float* seed,
                                  int64_t h, int64_t w, int64_t radius, float* grad,
                                  bool accumulate, float* scratch) noexcept {
  const int64_t rh = min_i64(radius, w - 1);
  const int64_t rv = min_i64(radius, h - 1);
  float* tg = scratch;            // h * w
  float* index_pad = tg + h * w;  // w + 2 rh: argcol's row, its padding matching no column
  float* value_pad = index_pad + w + 2 * kDirectMaxRadius;  // w + 2 rh: tg's row, padded with 0
  float* sums = value_pad + w + 2 * kDirectMaxRadius;       // w: one row of routed sums

  // Column pass's adjoint: seed -> tg.
  if (rv == 0) {
    for_each_lane(h * w, [&](auto ops, int64_t p) {
      using O = decltype(ops);
      O::store(tg + p, O::set(0.0f) + O::load(seed + p));  // from +0, like every other sum
    });
  } else if (rv <= kGatherMaxRadius) {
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
          for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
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
        for_each_lane(w, [&](auto ops, int64_t j) LOL_INLINE_LAMBDA {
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
      for (int64_t j = 0; j < w; ++j)
        tg[index_at(argrow, i * w + j) * w + j] += seed[i * w + j];
    }
  }

  // Row pass's adjoint: tg -> grad, one row at a time.
  const bool gather = rh <= kGatherMaxRadius && w <= kFloatIndexLimit;
  for (int64_t k = 0; k < h; ++k) {
    const float* tg_row = tg + k * w;
    const float* col_row = argcol + k * w;
    float* out = grad + k * w;
    if (rh == 0) {
      copy_floats(tg_row, w, sums);
    } else if (gather) {
      for (int64_t d = 0; d < rh; ++d) {
        index_pad[d] = index_pad[rh + w + d] = index_bits(-1);
        value_pad[d] = value_pad[rh + w + d] = 0.0f;
      }
      copy_floats(col_row, w, index_pad + rh);
      copy_floats(tg_row, w, value_pad + rh);
      with_taps(2 * rh + 1, [&](auto taps) LOL_INLINE_LAMBDA {
        for_each_lane_group(w, [&](auto ops, int64_t c, auto lanes) LOL_INLINE_LAMBDA {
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
      for (int64_t j = 0; j < w; ++j)
        sums[index_at(col_row, j)] += tg_row[j];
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
