// The plane-level kernels of one SIMD target, as a table of function pointers. One table per
// target is built in src/kernels/target_*.cpp (each compiled with that target's flags); the
// dispatcher (src/dispatch.cpp) picks one at run time. Kernels are noexcept and never allocate:
// the caller passes every buffer. Every plane is (H, W), row-major, contiguous.
#pragma once

#include <cstdint>

namespace lol::kernels {

// Derived once from lol::Options for the boundary extractor.
//   E = clamp((n - offset) * ramp_scale, 0, 1),  n = sqrt(gx^2 + gy^2),
// which is clamp((u - t) / (1 - t), 0, 1) with u = n / g_full, without a division per pixel.
// ramp_scale is 1 / ((1 - t) g_full) rounded up when needed so that a full-range step
// (n = g_full) still gives E = 1 exactly (edge_params() in src/edges.cpp).
struct EdgeParams {
  bool central = false;       // central differences instead of Sobel
  float offset = 0.4f;        // t g_full, where the ramp starts
  float ramp_scale = 0.125f;  // dE/dn on the ramp
};

// The direct window scan costs 2r + 1 taps per pixel and pass; van Herk / Gil-Werman three
// compares whatever r, plus transposes for the row pass. The direct scan runs up to
// direct_max_radius(), the crossover first measured on AVX-512 (docs/performance.md): without
// indices, van Herk won from r = 3 on planes up to 256 wide, while on wide planes (1024), which
// stream from beyond L2, the direct scan's sequential rows keep it ahead up to r = 4 (at r = 5 van
// Herk took 0.75x of its time at 1024 x 1024, 0.91x at 512 x 512, before the direct scans rolled
// and shared rows); with indices, from r = kDirectMaxRadiusIndexed + 1 (re-measured on the Zen 3
// machine: direct with indices up to r = 4 took the loss at (32, 3, 64, 64) 1.00x at r = 3 and
// 1.01-1.04x at r = 4, minima 1.03-1.07x). On the Zen 3 machine, since then, the rolling direct
// scans stayed ahead up to r = 8 on planes of 4 MB and more; on the Zen 5 machine up to r = 5
// (below).
// kDirectMaxRadius bounds every direct scan (and the unrolled window lengths).
inline constexpr int64_t kDirectMaxRadius = 12;
inline constexpr int64_t kDirectMaxRadiusIndexed = 2;
// Without indices: planes under 256 wide, and planes 256 wide or more. The second bound was 512
// until the Zen 3 machine measured the direct scans at 0.82-0.89x van Herk's time at 256 x 256
// and r = 3-4, 0.70-0.87x at 384 x 384 (lol_dilate of the builds side by side, min and median of
// 100-200 interleaved calls).
inline constexpr int64_t kDirectMaxRadiusValues = 2;      // planes under 256 wide
inline constexpr int64_t kDirectMaxRadiusValuesWide = 4;  // planes 256 wide or more
// Planes 512 wide or more of at least kHugePlanePixels (4 MB), without indices: on the Zen 3
// machine van Herk's round trip of a plane of row maxima goes beyond what its shared L3 keeps,
// while the direct scans roll through a ring of rows (dilate_plane_rolling). At 1024 x 1024 and
// 2048 x 512 the direct scans took 0.65-0.8x van Herk's time at r = 5 and 6, 0.78-0.95x at r = 8,
// about 1.0x at r = 10 and 1.35-1.5x at r = 12; at 1024 x 256 (1 MB) 1.1x at r = 6 already
// (lol_dilate of the two builds side by side, min and median of 60-150 interleaved calls). On the
// Zen 5 machine (1 MB of L2 per core), at 1024 x 1024, van Herk took 0.69-0.76x the direct scans'
// time at r = 8, 0.83-0.88x at r = 7, 0.90-0.95x at r = 6 and 1.02-1.10x at r = 5 (medians of 41-81
// interleaved calls, each build first in one run and second in the other).
inline constexpr int64_t kDirectMaxRadiusValuesHuge = 5;
// The same planes with indices (pred's dilation in the loss, the dilation's backward): the loss
// at (1, 3, 1024, 1024) took 0.83-0.89x at r = 3 and 4, 0.88-0.90x at r = 5, 0.93-0.97x at r = 6
// and 0.98-1.0x at r = 8 with the direct scans (lol_loss of the builds side by side, medians of
// 16-20 interleaved calls). On the Zen 5 machine, direct scans against van Herk: 0.92-0.96x at
// r = 7, 0.99-1.0x at r = 8 (medians of 31, each build first in one run and second in the other).
inline constexpr int64_t kDirectMaxRadiusIndexedHuge = 7;
// The column pass alone, which takes four output rows per sweep (their windows share their
// middle rows), runs direct up to here on every plane, with indices or without. On the Zen 3
// machine, against van Herk: with indices the loss took 0.96x at r = 3 and 0.98-0.99x at r = 4 at
// (32, 3, 64, 64), 0.96x at r = 3 and 4 at (8, 3, 256, 256), and 1.02-1.03x at r = 6 (lol_loss of
// the builds side by side, medians of 60-200 interleaved calls, two runs); without, lol_dilate of
// one plane took 0.98-1.02x at 64 x 64, 0.90-0.95x at 128 x 128 and 0.85-0.88x at 192 x 192 at
// r = 3 and 4 (medians of 600).
inline constexpr int64_t kDirectMaxRadiusColumns = 4;
// On AVX-512 the row pass runs in registers up to here, at every width, with or without indices,
// instead of the direct scans and van Herk (dilate_rows_in_registers in dilate_kernels.inl). On
// the Zen 5 machine the loss at (32, 3, 64, 64) took 0.90x at r = 1, 0.83-0.85x at r = 2,
// 0.87-0.89x at r = 4 and 1.00x at r = 8; lol_dilate 0.64-0.80x from r = 2 to 15 at 64 x 64 and
// 256 x 256 (1.02x at 256 x 256, r = 1) and at 1024 x 1024 from r = 8 (r <= 5 rolls, unchanged).
inline constexpr int64_t kInRegistersMaxRadius = 15;
// And without indices, streamed along the row, up to here (dilate_rows_streaming), on rows of
// more vectors than the pass's lag in steps (streaming_lag() in dilate_kernels.inl: 4 at r = 16,
// up to 7), so that a row outlasts the steps that make the row before's last outputs. Since the
// rows share one stream (stop 46), rows narrower than 256 stream too: against van Herk on the
// transposed plane, lol_dilate of one plane took 0.72-0.80x at 128 x 128 and 0.61-0.70x at
// 200 x 200 (r = 16 to 63), 0.80-0.86x at 84 x 84 and 0.73-0.83x at 96 x 96 (r = 16 to 32),
// 0.71x at 65 x 65 (r = 16) (dlmopen pairs, medians of 201, the new build second). When the pass
// came in, each row on its own, on the Zen 5 machine, against van Herk (lol_dilate of one plane,
// dlmopen pairs, both orders): 0.76-0.78x at 256 x 256 and 0.63-0.67x at 1024 x 1024 at r = 16,
// 0.89-0.94x and 0.73-0.78x at r = 32, 0.90-0.95x at r = 48 and 63 at 256 x 256; at 128 x 128
// 0.94x at r = 16 and 1.11x at r = 32, and at 64 x 64 1.0-1.2x from r = 16 (the row's 4 vectors
// took 11 steps). With each row's first and last steps unrolled later, another 0.79-0.88x at
// 256 x 256 from r = 16 to 48.
inline constexpr int64_t kStreamingMaxRadius = 63;
// On planes of at least this many pixels (1 MB, this machine's L2) the streamed row pass makes
// its windows of 4 from in-vector shifts instead of four loads of the row, one float apart: its
// loads are what waits there (lol_dilate of one plane, dlmopen pairs, both orders, r = 32:
// 0.73-0.81x at 1024 x 1024, 0.77-0.80x at 256 x 4096, 0.87-0.91x at 4096 x 256, 0.78-0.80x at
// 2048 x 2048, 0.96-0.99x at 512 x 512; at 256 x 256 the shifts took 1.02-1.05x).
inline constexpr int64_t kStreamingShiftsMinPixels = int64_t{1} << 18;
inline constexpr int64_t kHugePlanePixels = int64_t{1} << 20;
// Planes of at least this many pixels (512 KB of row maxima, half of this machine's L2) dilate
// rolling, row by row, when both passes are direct and no indices are wanted: their row maxima
// would not stay in cache. Smaller planes keep the two whole passes (measured, runs in random
// order, min of 10: rolling's per-row dispatch makes a 64 x 64 plane 1.5x slower, 256 x 256 0.98x
// at r = 1 and 1.16x at r = 2; 1024 x 1024 takes 0.74x at r = 1 and 0.80x at r = 2).
inline constexpr int64_t kRollingMinPixels = int64_t{1} << 17;
// On AVX-512, whose row pass runs in registers, only r = 1 rolls: from r = 2 the row pass in
// registers and the direct column pass over a whole plane of row maxima win, although the plane
// goes beyond L2 and back. On the Zen 5 machine, against rolling (lol_dilate of one plane, dlmopen
// pairs, both orders, medians of 61-101 calls): at 1024 x 1024 0.89x at r = 2, 0.78x at r = 3,
// 0.74x at r = 4 and 0.69x at r = 5; at 2048 x 512 and 4096 x 256 0.90-0.95x at r = 2 and
// 0.83-0.89x at r = 3 to 5; at 512 x 512 0.93x at r = 2 and 0.80-0.85x at r = 3 and 4; at
// 512 x 256 1.00x at r = 2 and 0.79-0.90x at r = 3 and 4. At r = 1 rolling stays ahead (1.24x
// without it at 1024 x 1024).
inline constexpr int64_t kRollingMaxRadiusInRegisters = 1;
inline int64_t direct_max_radius(int64_t height, int64_t width, bool with_index) {
  const bool huge = width >= 512 && height * width >= kHugePlanePixels;
  if (with_index) return huge ? kDirectMaxRadiusIndexedHuge : kDirectMaxRadiusIndexed;
  if (width < 256) return kDirectMaxRadiusValues;
  return huge ? kDirectMaxRadiusValuesHuge : kDirectMaxRadiusValuesWide;
}
// Van Herk runs groups of at most this many columns side by side (four vectors of the widest
// target): its scratch is sized for it.
inline constexpr int64_t kVanHerkGroupFloats = 64;
// Van Herk's row pass runs on strips of this many rows, transposed, so that the strips stay in
// cache whatever the plane's size.
inline constexpr int64_t kVanHerkRowStrip = 16;
// Floats of padding per row of the row maxima when both passes are van Herk.
inline constexpr int64_t kVanHerkRowPad = 16;
// The dilation's backward gathers the 2r + 1 candidates of each pixel up to this radius and
// scatters beyond: measured on dense seeds, the scatter wins from r = 8. Sparse seeds scatter at
// every radius (seeds_sparse() in dilate_kernels.inl).
inline constexpr int64_t kGatherMaxRadius = 6;

// The loss's vanish seeds go straight into its gradient, scattered, when fewer than
// (2r + 1) / kDirectTapsPerSeed of a plane's pixels hold one (r <= kGatherMaxRadius; beyond,
// always): the crossover against the gather (dilate_kernels.inl).
inline constexpr int64_t kDirectTapsPerSeed = 30;
// The most seeds the scatter lists at once: AVX-512 lists a plane's nonzero seeds (three slots
// each) before it adds them, and up to kGatherMaxRadius it lists them all before it knows they are
// sparse; the last row may run a row's width over, and a vector's store 16 slots beyond.
inline int64_t listed_seeds_capacity(int64_t height, int64_t width, int64_t radius) {
  const int64_t r = radius < kGatherMaxRadius ? radius : kGatherMaxRadius;
  return (2 * r + 1) * height * width / kDirectTapsPerSeed + width + 16;
}

// Floats of scratch the kernels below need for a plane of width W (and height H for dilation).
inline int64_t edges_scratch(int64_t width) {
  return 4 * (width + 2);
}
inline int64_t edges_backward_scratch(int64_t width) {
  return 8 * width + 7 * (width + 2);
}
// Enough for dilate() and dilate_plane() at every radius up to `radius` (a batch's largest).
int64_t dilate_scratch(int64_t height, int64_t width, int64_t radius);
// Enough for dilate_backward() at every radius up to `radius`, accumulating or not.
inline int64_t dilate_backward_scratch(int64_t height, int64_t width, int64_t radius) {
  const int64_t stages = height * width + 5 * width + 8 * kDirectMaxRadius;
  const int64_t lists = 3 * listed_seeds_capacity(height, width, radius);
  return stages > lists ? stages : lists;
}

// Partial sums of one plane of the loss, before N, w_b, lambda.
struct LossSums {
  double emerge = 0.0;
  double vanish = 0.0;
};

// The loss's nonzero vanish seeds, listed by loss_terms as it makes them, for dilate_backward to
// add without reading the plane of seeds for them again: on AVX-512, on planes whose width is a
// multiple of 16 (elsewhere loss_terms lists nothing and rows stays 0).
struct SeedListing {
  const float* argrow = nullptr;  // from dilate(): the row of each seed's column-window arg-max
  int64_t height = 0;
  int64_t width = 0;
  int64_t radius = 0;
  float* slots = nullptr;  // the scratch that dilate_backward is then given
  int64_t rows = 0;        // out: the seeds of rows [0, rows) are listed
  int64_t listed = 0;      // out: how many
};

struct KernelTable {
  const char* name;

  // E(x) into e. When gxq is not null, also gxq = gx * q and gyq = gy * q with q = dE/dn / n on
  // the ramp (t < u < 1) and 0 elsewhere: what the backward pass needs.
  void (*edges)(const EdgeParams& p, const float* x, int64_t height, int64_t width, float* e,
                float* gxq, float* gyq, float* scratch) noexcept;

  // grad = scale * (dE/dx)^T g, from the gxq, gyq of edges().
  void (*edges_backward)(const EdgeParams& p, const float* g, const float* gxq, const float* gyq,
                         int64_t height, int64_t width, float scale, float* grad,
                         float* scratch) noexcept;

  // out = Dilate_r(a). When argcol is not null (then argrow too): argcol[i*W + j] is the column of
  // the row-window maximum of row i around j, argrow[i*W + j] the row of out[i, j]'s arg-max; the
  // arg-max of out[i, j] is (argrow[i*W+j], argcol[argrow[i*W+j]*W + j]). Indices are int32 bit
  // patterns stored in float slots (read them with index_at()).
  void (*dilate)(const float* a, int64_t height, int64_t width, int64_t radius, float* out,
                 float* argcol, float* argrow, float* scratch) noexcept;

  // grad = (or, when accumulate, +=) the vector-Jacobian product of dilate() at seed, from the
  // argcol, argrow that dilate() wrote for the same plane and radius. Sums in the documented
  // two-stage order (docs/loss.md), except when accumulating sparse seeds (fewer than
  // (2r + 1) / 30 nonzero, or any seeds beyond kGatherMaxRadius): then each nonzero seed is added
  // straight into grad at its arg-max, the seeds in row-major order. The choice depends on the
  // seeds alone, so every target and thread count takes it alike. listing (may be null; only
  // with accumulate) is what loss_terms listed of these seeds, into this scratch.
  void (*dilate_backward)(const float* argcol, const float* argrow, const float* seed,
                          int64_t height, int64_t width, int64_t radius, float* grad,
                          bool accumulate, float* scratch, const SeedListing* listing) noexcept;

  // The loss terms of one plane. Returns sum E_pred * M * (1 - P(d_prev)) and
  // sum E_prev * M * (1 - P(d_pred)). When g is not null: g = M * (1 - P(d_prev)) (dL/dE_pred of
  // the emerge term) and d_pred is overwritten with -E_prev * M * P'(d_pred) (dL/dDilate(E_pred)
  // of the vanish term), each seed raised to seed_floor (<= 0) if below it. mask may be null (all
  // ones). listing (may be null; only with g) is filled in for dilate_backward, count being its
  // height times its width.
  LossSums (*loss_terms)(const float* e_pred, const float* e_prev, const float* d_prev,
                         float* d_pred, const float* mask, int64_t count, float kappa,
                         float seed_floor, float* g, SeedListing* listing) noexcept;

  // The chessboard (L-infinity) distance from every pixel of an (h, w) plane to the nearest pixel
  // with e > 0, capped at cap < INT32_MAX (every pixel gets cap when there is none).
  void (*chessboard_distance)(const float* e, int64_t height, int64_t width, int32_t cap,
                              int32_t* distance) noexcept;

  // The largest distance[p] over the n pixels with target[p] > 0 and, when mask is not null,
  // mask[p] >= threshold; 0 when there is none.
  int32_t (*max_distance)(const float* target, const int32_t* distance, const float* mask,
                          float threshold, int64_t count) noexcept;

  // Whether every float of data[0, count) has a magnitude whose bits are below limit_bits
  // (<= 0x7f800000, Inf's bits): NaN and Inf always fail.
  bool (*all_magnitudes_below)(const float* data, int64_t count, uint32_t limit_bits) noexcept;
};

const KernelTable& scalar_table() noexcept;
const KernelTable& sse2_table() noexcept;
const KernelTable& avx2_table() noexcept;
const KernelTable& avx512_table() noexcept;

// Reads an index stored by dilate().
inline int32_t index_at(const float* slots, int64_t k) noexcept {
  int32_t value;
  __builtin_memcpy(&value, slots + k, sizeof value);
  return value;
}

}  // namespace lol::kernels
