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

// Row pass, direct: out[j] = max row[max(0, j-r) .. min(w-1, j+r)], 1 <= r <= kDirectMaxRadius.
inline void dilate_row_direct(const float* row, int64_t w, int64_t r, float* out, float* argcol,
                              float* pad, float* offsets) noexcept {
  for (int64_t k = 0; k < r; ++k)
    pad[k] = pad[r + w + k] = kMinusInf;
  for (int64_t j = 0; j < w; ++j)
    pad[r + j] = row[j];
  const int64_t span = 2 * r;
  const bool want_index = argcol != nullptr;
  for_each_lane(w, [&](auto ops, int64_t j) {
    using O = decltype(ops);
    auto best = O::load(pad + j);
    auto offset = O::set(0.0f);
    for (int64_t k = 1; k <= span; ++k) {
      const auto v = O::load(pad + j + k);
      const auto greater = v > best;
      best = O::select(greater, v, best);
      if (want_index) offset = O::select(greater, O::set(static_cast<float>(k)), offset);
    }
    O::store(out + j, best);
    if (want_index) O::store(offsets + j, offset);
  });
  if (!want_index) return;
  for (int64_t j = 0; j < w; ++j) {
    // Only the left padding can win a tie (with -inf values); the clamp maps it to column 0.
    const int64_t col = j - r + static_cast<int64_t>(offsets[j]);
    argcol[j] = index_bits(min_i64(max_i64(col, max_i64(j - r, 0)), min_i64(j + r, w - 1)));
  }
}

// Column pass, direct, 1 <= r <= kDirectMaxRadius: out[i] = max t[max(0, i-r) .. min(h-1, i+r)].
inline void dilate_columns_direct(const float* t, int64_t h, int64_t w, int64_t r, float* out,
                                  float* argrow) noexcept {
  const bool want_index = argrow != nullptr;
  for (int64_t i = 0; i < h; ++i) {
    const int64_t lo = max_i64(i - r, 0), hi = min_i64(i + r, h - 1);
    for_each_lane(w, [&](auto ops, int64_t j) {
      using O = decltype(ops);
      auto best = O::load(t + lo * w + j);
      auto index = O::set(index_bits(lo));
      for (int64_t k = lo + 1; k <= hi; ++k) {
        const auto v = O::load(t + k * w + j);
        const auto greater = v > best;
        best = O::select(greater, v, best);
        if (want_index) index = O::select(greater, O::set(index_bits(k)), index);
      }
      O::store(out + i * w + j, best);
      if (want_index) O::store(argrow + i * w + j, index);
    });
  }
}

// Column pass, van Herk / Gil-Werman, any r >= 1; vectorised along the rows.
// g, h, gi, hi: h * w floats each.
inline void dilate_columns_van_herk(const float* t, int64_t height, int64_t w, int64_t r,
                                    float* out, float* argrow, float* g, float* h, float* gi,
                                    float* hi) noexcept {
  const int64_t k = 2 * r + 1;
  const bool want_index = argrow != nullptr;
  for (int64_t start = 0; start < height; start += k) {
    const int64_t end = min_i64(start + k, height) - 1;
    for (int64_t j = 0; j < w; ++j) {
      g[start * w + j] = t[start * w + j];
      gi[start * w + j] = index_bits(start);
      h[end * w + j] = t[end * w + j];
      hi[end * w + j] = index_bits(end);
    }
    for (int64_t i = start + 1; i <= end; ++i) {
      for_each_lane(w, [&](auto ops, int64_t j) {
        using O = decltype(ops);
        const auto v = O::load(t + i * w + j), before = O::load(g + (i - 1) * w + j);
        const auto greater = v > before;
        O::store(g + i * w + j, O::select(greater, v, before));
        if (want_index) {
          O::store(gi + i * w + j,
                   O::select(greater, O::set(index_bits(i)), O::load(gi + (i - 1) * w + j)));
        }
      });
    }
    for (int64_t i = end - 1; i >= start; --i) {
      for_each_lane(w, [&](auto ops, int64_t j) {
        using O = decltype(ops);
        const auto v = O::load(t + i * w + j), after = O::load(h + (i + 1) * w + j);
        const auto at_least = v >= after;
        O::store(h + i * w + j, O::select(at_least, v, after));
        if (want_index) {
          O::store(hi + i * w + j,
                   O::select(at_least, O::set(index_bits(i)), O::load(hi + (i + 1) * w + j)));
        }
      });
    }
  }
  for (int64_t i = 0; i < height; ++i) {
    const int64_t a = max_i64(i - r, 0), b = min_i64(i + r, height - 1);
    float* out_row = out + i * w;
    float* arg_row = want_index ? argrow + i * w : nullptr;
    if (a / k == b / k) {
      // One block: [a, b] is g[b] when a starts the block, else h[a] (then b ends the plane).
      const bool from_start = a % k == 0;
      const float* value = from_start ? g + b * w : h + a * w;
      const float* index = from_start ? gi + b * w : hi + a * w;
      for (int64_t j = 0; j < w; ++j)
        out_row[j] = value[j];
      if (arg_row) {
        for (int64_t j = 0; j < w; ++j)
          arg_row[j] = index[j];
      }
      continue;
    }
    for_each_lane(w, [&](auto ops, int64_t j) {
      using O = decltype(ops);
      const auto hv = O::load(h + a * w + j), gv = O::load(g + b * w + j);
      const auto take_h = hv >= gv;  // h covers the smaller indices: it wins ties
      O::store(out_row + j, O::select(take_h, hv, gv));
      if (arg_row) {
        O::store(arg_row + j, O::select(take_h, O::load(hi + a * w + j), O::load(gi + b * w + j)));
      }
    });
  }
}

// out (w x h) = the transpose of in (h x w); 8 x 8 tiles keep both sides in cache lines.
inline void transpose(const float* in, int64_t h, int64_t w, float* out) noexcept {
  constexpr int64_t kTile = 8;
  for (int64_t i0 = 0; i0 < h; i0 += kTile) {
    for (int64_t j0 = 0; j0 < w; j0 += kTile) {
      const int64_t i1 = min_i64(i0 + kTile, h), j1 = min_i64(j0 + kTile, w);
      for (int64_t i = i0; i < i1; ++i) {
        for (int64_t j = j0; j < j1; ++j)
          out[j * h + i] = in[i * w + j];
      }
    }
  }
}

inline void dilate_plane(const float* a, int64_t h, int64_t w, int64_t radius, float* out,
                         float* argcol, float* argrow, float* scratch) noexcept {
  const int64_t rh = min_i64(radius, w - 1);  // a window of r >= w - 1 already spans the row
  const int64_t rv = min_i64(radius, h - 1);
  float* t = scratch;  // h * w: the row maxima
  float* rows = t + h * w;
  // Row pass.
  for (int64_t i = 0; i < h; ++i) {
    const float* row = a + i * w;
    float* t_row = t + i * w;
    float* col_row = argcol ? argcol + i * w : nullptr;
    if (rh == 0) {
      for (int64_t j = 0; j < w; ++j)
        t_row[j] = row[j];
      if (col_row) {
        for (int64_t j = 0; j < w; ++j)
          col_row[j] = index_bits(j);
      }
    } else if (rh <= kDirectMaxRadius) {
      dilate_row_direct(row, w, rh, t_row, col_row, rows, rows + w + 2 * kDirectMaxRadius);
    } else {
      break;  // large r: all rows at once below, vectorised on the transposed plane
    }
  }
  if (rh > kDirectMaxRadius) {
    // The row pass is the column pass of the transposed plane: van Herk vectorised along what
    // were the columns, its smallest-row tie rule the smallest column here.
    float* a_t = rows + 6 * w + 2 * kDirectMaxRadius + 4 * h * w;
    float* t_t = a_t + h * w;
    float* index_t = t_t + h * w;
    float* planes = rows + 6 * w + 2 * kDirectMaxRadius;
    transpose(a, h, w, a_t);
    dilate_columns_van_herk(a_t, w, h, rh, t_t, argcol ? index_t : nullptr, planes, planes + h * w,
                            planes + 2 * h * w, planes + 3 * h * w);
    transpose(t_t, w, h, t);
    if (argcol) transpose(index_t, w, h, argcol);
  }
  // Column pass.
  if (rv == 0) {
    for (int64_t p = 0; p < h * w; ++p)
      out[p] = t[p];
    if (argrow) {
      for (int64_t i = 0; i < h; ++i) {
        for (int64_t j = 0; j < w; ++j)
          argrow[i * w + j] = index_bits(i);
      }
    }
  } else if (rv <= kDirectMaxRadius) {
    dilate_columns_direct(t, h, w, rv, out, argrow);
  } else {
    float* planes = rows + 6 * w + 2 * kDirectMaxRadius;
    dilate_columns_van_herk(t, h, w, rv, out, argrow, planes, planes + h * w, planes + 2 * h * w,
                            planes + 3 * h * w);
  }
}
