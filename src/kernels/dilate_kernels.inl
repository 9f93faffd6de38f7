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

// Column pass, van Herk / Gil-Werman, any r >= 1; vectorised along the rows. The window of output
// row i ends in the block of b = min(i + r, H - 1) and starts in that block or the one before, so
// blocks are made one at a time and the rows they complete written right away: g, h, gi, hi hold
// two blocks each (van_herk_rows(height, r) * w floats), not the plane, and stay in cache.
inline int64_t van_herk_rows(int64_t height, int64_t r) noexcept {
  return 2 * min_i64(2 * r + 1, height);
}

inline void dilate_columns_van_herk(const float* t, int64_t height, int64_t w, int64_t r,
                                    float* out, float* argrow, float* g, float* h, float* gi,
                                    float* hi) noexcept {
  const int64_t k = 2 * r + 1;
  const int64_t block_rows = min_i64(k, height);
  const int64_t blocks = (height + k - 1) / k;
  const bool want_index = argrow != nullptr;
  // Row `row` of a two-block ring buffer: block m lives in slot m % 2.
  auto at = [&](float* base, int64_t row) {
    const int64_t m = row / k;
    return base + ((m & 1) * block_rows + (row - m * k)) * w;
  };
  for (int64_t m = 0; m < blocks; ++m) {
    const int64_t start = m * k, end = min_i64(start + k, height) - 1;
    for (int64_t j = 0; j < w; ++j) {
      at(g, start)[j] = t[start * w + j];
      at(gi, start)[j] = index_bits(start);
      at(h, end)[j] = t[end * w + j];
      at(hi, end)[j] = index_bits(end);
    }
    for (int64_t i = start + 1; i <= end; ++i) {
      const float *g_before = at(g, i - 1), *gi_before = at(gi, i - 1);
      float *g_row = at(g, i), *gi_row = at(gi, i);
      for_each_lane(w, [&](auto ops, int64_t j) {
        using O = decltype(ops);
        const auto v = O::load(t + i * w + j), before = O::load(g_before + j);
        const auto greater = v > before;
        O::store(g_row + j, O::select(greater, v, before));
        if (want_index) {
          O::store(gi_row + j, O::select(greater, O::set(index_bits(i)), O::load(gi_before + j)));
        }
      });
    }
    for (int64_t i = end - 1; i >= start; --i) {
      const float *h_after = at(h, i + 1), *hi_after = at(hi, i + 1);
      float *h_row = at(h, i), *hi_row = at(hi, i);
      for_each_lane(w, [&](auto ops, int64_t j) {
        using O = decltype(ops);
        const auto v = O::load(t + i * w + j), after = O::load(h_after + j);
        const auto at_least = v >= after;
        O::store(h_row + j, O::select(at_least, v, after));
        if (want_index) {
          O::store(hi_row + j, O::select(at_least, O::set(index_bits(i)), O::load(hi_after + j)));
        }
      });
    }
    // The rows whose window ends in this block.
    const int64_t first = max_i64(start - r, 0);
    const int64_t last = m + 1 == blocks ? height - 1 : end - r;
    for (int64_t i = first; i <= last; ++i) {
      const int64_t a = max_i64(i - r, 0), b = min_i64(i + r, height - 1);
      float* out_row = out + i * w;
      float* arg_row = want_index ? argrow + i * w : nullptr;
      if (a / k == b / k) {
        // One block: [a, b] is g[b] when a starts the block, else h[a] (then b ends the plane).
        const bool from_start = a % k == 0;
        const float* value = from_start ? at(g, b) : at(h, a);
        const float* index = from_start ? at(gi, b) : at(hi, a);
        for (int64_t j = 0; j < w; ++j)
          out_row[j] = value[j];
        if (arg_row) {
          for (int64_t j = 0; j < w; ++j)
            arg_row[j] = index[j];
        }
        continue;
      }
      const float *h_a = at(h, a), *g_b = at(g, b), *hi_a = at(hi, a), *gi_b = at(gi, b);
      for_each_lane(w, [&](auto ops, int64_t j) {
        using O = decltype(ops);
        const auto hv = O::load(h_a + j), gv = O::load(g_b + j);
        const auto take_h = hv >= gv;  // h covers the smaller indices: it wins ties
        O::store(out_row + j, O::select(take_h, hv, gv));
        if (arg_row) {
          O::store(arg_row + j, O::select(take_h, O::load(hi_a + j), O::load(gi_b + j)));
        }
      });
    }
  }
}

// out (w x h) = the transpose of in (h x w), in 8 x 8 tiles staged through a local buffer: with a
// power-of-two width the 8 source and 8 destination lines of a tile share a cache set, and
// reading all of one before writing any of the other keeps them from evicting each other.
inline void transpose(const float* in, int64_t h, int64_t w, float* out) noexcept {
  constexpr int64_t kTile = 8;
  float tile[kTile][kTile];
  for (int64_t i0 = 0; i0 < h; i0 += kTile) {
    for (int64_t j0 = 0; j0 < w; j0 += kTile) {
      const int64_t rows = min_i64(kTile, h - i0), cols = min_i64(kTile, w - j0);
      for (int64_t i = 0; i < rows; ++i) {
        for (int64_t j = 0; j < cols; ++j)
          tile[j][i] = in[(i0 + i) * w + j0 + j];
      }
      for (int64_t j = 0; j < cols; ++j) {
        for (int64_t i = 0; i < rows; ++i)
          out[(j0 + j) * h + i0 + i] = tile[j][i];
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
    float* planes = rows + 6 * w + 2 * kDirectMaxRadius;
    const int64_t ring = van_herk_rows(w, rh) * h;  // the transposed plane: w rows of h
    float* a_t = planes + 4 * ring;
    float* t_t = a_t + h * w;
    float* index_t = t_t + h * w;
    transpose(a, h, w, a_t);
    dilate_columns_van_herk(a_t, w, h, rh, t_t, argcol ? index_t : nullptr, planes, planes + ring,
                            planes + 2 * ring, planes + 3 * ring);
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
    const int64_t ring = van_herk_rows(h, rv) * w;
    dilate_columns_van_herk(t, h, w, rv, out, argrow, planes, planes + ring, planes + 2 * ring,
                            planes + 3 * ring);
  }
}
