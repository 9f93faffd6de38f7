// Transposes of float tiles, for the kernels that run a pass along rows as a pass along columns
// (the value-only van Herk row pass). Included by target_impl.inl inside a per-target namespace.
//
// A tile is V::width x V::width, transposed in registers with the target's shuffles; which code a
// target gets follows V::width (not the compiler's flags alone), so that a -march=native build
// still gives each target its own width.

template <int64_t Width>
struct TileTranspose {
  // out[j * out_stride + i] = in[i * in_stride + j] for i, j < Width.
  static void run(const float* in, int64_t in_stride, float* out, int64_t out_stride) noexcept {
    for (int64_t i = 0; i < Width; ++i) {
      for (int64_t j = 0; j < Width; ++j)
        out[j * out_stride + i] = in[i * in_stride + j];
    }
  }
};

#if defined(LOL_TARGET_ARCH) && defined(__AVX512F__)
template <>
struct TileTranspose<16> {
  static void run(const float* in, int64_t in_stride, float* out, int64_t out_stride) noexcept {
    __m512 rows[16], pairs[16];
    for (int i = 0; i < 16; ++i)
      rows[i] = _mm512_loadu_ps(in + i * in_stride);
    // Within each 128-bit lane L (columns 4L .. 4L + 3): rows 2i, 2i + 1 interleaved.
    for (int i = 0; i < 8; ++i) {
      pairs[2 * i] = _mm512_unpacklo_ps(rows[2 * i], rows[2 * i + 1]);
      pairs[2 * i + 1] = _mm512_unpackhi_ps(rows[2 * i], rows[2 * i + 1]);
    }
    // quads[g][c], lane L: rows 4g .. 4g + 3 of column 4L + c.
    __m512 quads[4][4];
    for (int g = 0; g < 4; ++g) {
      const __m512d lo = _mm512_castps_pd(pairs[4 * g]), hi = _mm512_castps_pd(pairs[4 * g + 1]);
      const __m512d lo2 = _mm512_castps_pd(pairs[4 * g + 2]);
      const __m512d hi2 = _mm512_castps_pd(pairs[4 * g + 3]);
      quads[g][0] = _mm512_castpd_ps(_mm512_unpacklo_pd(lo, lo2));
      quads[g][1] = _mm512_castpd_ps(_mm512_unpackhi_pd(lo, lo2));
      quads[g][2] = _mm512_castpd_ps(_mm512_unpacklo_pd(hi, hi2));
      quads[g][3] = _mm512_castpd_ps(_mm512_unpackhi_pd(hi, hi2));
    }
    // Column 4L + c is lane L of quads[0..3][c].
    for (int c = 0; c < 4; ++c) {
      const __m512 low01 = _mm512_shuffle_f32x4(quads[0][c], quads[1][c], 0x44);
      const __m512 low23 = _mm512_shuffle_f32x4(quads[2][c], quads[3][c], 0x44);
      const __m512 high01 = _mm512_shuffle_f32x4(quads[0][c], quads[1][c], 0xEE);
      const __m512 high23 = _mm512_shuffle_f32x4(quads[2][c], quads[3][c], 0xEE);
      _mm512_storeu_ps(out + (0 + c) * out_stride, _mm512_shuffle_f32x4(low01, low23, 0x88));
      _mm512_storeu_ps(out + (4 + c) * out_stride, _mm512_shuffle_f32x4(low01, low23, 0xDD));
      _mm512_storeu_ps(out + (8 + c) * out_stride, _mm512_shuffle_f32x4(high01, high23, 0x88));
      _mm512_storeu_ps(out + (12 + c) * out_stride, _mm512_shuffle_f32x4(high01, high23, 0xDD));
    }
  }
};
#endif

#if defined(LOL_TARGET_ARCH) && defined(__AVX__)
template <>
struct TileTranspose<8> {
  static void run(const float* in, int64_t in_stride, float* out, int64_t out_stride) noexcept {
    // Each 256-bit register is loaded as two halves, row i's and row i + 4's, so that the 128-bit
    // lanes never have to be exchanged: a 4 x 4 transpose inside each lane then gives whole
    // output rows (lane 0: rows 0 .. 3, lane 1: rows 4 .. 7). 16 shuffles instead of 24.
    for (int half = 0; half < 2; ++half) {
      __m256 rows[4];
      for (int i = 0; i < 4; ++i) {
        const float* at = in + i * in_stride + 4 * half;
        rows[i] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(at)),
                                       _mm_loadu_ps(at + 4 * in_stride), 1);
      }
      const __m256 t0 = _mm256_unpacklo_ps(rows[0], rows[1]),
                   t1 = _mm256_unpackhi_ps(rows[0], rows[1]);
      const __m256 t2 = _mm256_unpacklo_ps(rows[2], rows[3]),
                   t3 = _mm256_unpackhi_ps(rows[2], rows[3]);
      float* o = out + 4 * half * out_stride;
      _mm256_storeu_ps(o, _mm256_shuffle_ps(t0, t2, 0x44));
      _mm256_storeu_ps(o + out_stride, _mm256_shuffle_ps(t0, t2, 0xEE));
      _mm256_storeu_ps(o + 2 * out_stride, _mm256_shuffle_ps(t1, t3, 0x44));
      _mm256_storeu_ps(o + 3 * out_stride, _mm256_shuffle_ps(t1, t3, 0xEE));
    }
  }
};
#endif

#if defined(LOL_TARGET_ARCH) && defined(__SSE2__)
template <>
struct TileTranspose<4> {
  static void run(const float* in, int64_t in_stride, float* out, int64_t out_stride) noexcept {
    __m128 r0 = _mm_loadu_ps(in), r1 = _mm_loadu_ps(in + in_stride);
    __m128 r2 = _mm_loadu_ps(in + 2 * in_stride), r3 = _mm_loadu_ps(in + 3 * in_stride);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    _mm_storeu_ps(out, r0);
    _mm_storeu_ps(out + out_stride, r1);
    _mm_storeu_ps(out + 2 * out_stride, r2);
    _mm_storeu_ps(out + 3 * out_stride, r3);
  }
};
#endif

// The edges of transpose() below, past its whole tiles (whole_rows x whole_cols): when at least
// kOverlapMinLanes rows (columns) are left over (overlap_tail), one more row (column) of tiles
// moved back to end at the last one, which copies some floats again (the same values: in and out
// are distinct); what is left, one float at a time. Out of line, so that the whole tiles' loop
// stays as tight as it was (inlined, a 64-wide dilation at r = 4, where they never run, took
// 1.02-1.18x).
__attribute__((noinline)) inline void transpose_edges(const float* in, int64_t rows, int64_t cols,
                                                      int64_t in_stride, float* out,
                                                      int64_t out_stride, int64_t whole_rows,
                                                      int64_t whole_cols) noexcept {
  constexpr int64_t kTile = V::width;
  auto tile = [&](int64_t i, int64_t j) {
    TileTranspose<kTile>::run(in + i * in_stride + j, in_stride, out + j * out_stride + i,
                              out_stride);
  };
  const bool extra_rows = overlap_tail(whole_rows, rows);
  const bool extra_cols = overlap_tail(whole_cols, cols);
  if (extra_cols) {
    for (int64_t i = 0; i < whole_rows; i += kTile)
      tile(i, cols - kTile);
  }
  if (extra_rows) {
    for (int64_t j = 0; j < whole_cols; j += kTile)
      tile(rows - kTile, j);
    if (extra_cols) tile(rows - kTile, cols - kTile);
  }
  const int64_t rows_done = extra_rows ? rows : whole_rows;
  const int64_t cols_done = extra_cols ? cols : whole_cols;
  for (int64_t i = 0; i < rows_done; ++i) {
    for (int64_t j = cols_done; j < cols; ++j)
      out[j * out_stride + i] = in[i * in_stride + j];
  }
  for (int64_t i = rows_done; i < rows; ++i) {
    for (int64_t j = 0; j < cols; ++j)
      out[j * out_stride + i] = in[i * in_stride + j];
  }
}

// out (cols x rows, rows out_stride apart) = the transpose of in (rows x cols, in_stride apart):
// whole tiles in registers, then the edges (transpose_edges).
inline void transpose(const float* in, int64_t rows, int64_t cols, int64_t in_stride, float* out,
                      int64_t out_stride) noexcept {
  constexpr int64_t kTile = V::width;
  const int64_t whole_rows = rows - rows % kTile, whole_cols = cols - cols % kTile;
  for (int64_t i = 0; i < whole_rows; i += kTile) {
    for (int64_t j = 0; j < whole_cols; j += kTile)
      TileTranspose<kTile>::run(in + i * in_stride + j, in_stride, out + j * out_stride + i,
                                out_stride);
  }
  if (whole_rows < rows || whole_cols < cols) {
    transpose_edges(in, rows, cols, in_stride, out, out_stride, whole_rows, whole_cols);
  }
}
