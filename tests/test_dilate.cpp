// Tests of lol::dilate and lol::dilate_backward against a brute-force scalar reference.
//
// The reference scans each clipped (2r+1)^2 window in row-major order and keeps the first
// maximum (strict >), which is the library's tie rule: the lexicographically smallest
// (row, column). The backward sums in the library's documented order, in float: for each column
// j, the seeds of the outputs whose arg-max lies in row k, rows ascending (a partial sum per
// (k, j)); then into each pixel (k, c) the partial sums whose arg-max column is c, j ascending.
// So both passes are compared bitwise on every SIMD target (ctest runs this binary once per
// LOL_SIMD value), in both layouts and for several thread counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <ostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <lol/dilate.hpp>
#include <lol/error.hpp>

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int32_t kMaxRadius = std::numeric_limits<int32_t>::max();

struct Dims {
  int64_t batch, channels, height, width;
};

lol::Shape MakeShape(const Dims& d, lol::Layout layout) {
  lol::Shape s;
  s.batch = d.batch;
  s.channels = d.channels;
  s.height = d.height;
  s.width = d.width;
  s.layout = layout;
  return s;
}

int64_t Count(const Dims& d) {
  return d.batch * d.channels * d.height * d.width;
}

// ---- The reference -------------------------------------------------------------------------

// arg[p] = the row-major index of the first maximum of p's clipped window. A window equal to the
// previous pixel's (every window, once r >= max(H, W) - 1) reuses its scan.
std::vector<int64_t> RefArgmaxPlane(const float* a, int64_t h, int64_t w, int64_t r) {
  std::vector<int64_t> arg(static_cast<size_t>(h * w));
  int64_t last_i0 = -1, last_i1 = -1, last_j0 = -1, last_j1 = -1, last = -1;
  for (int64_t i = 0; i < h; ++i) {
    for (int64_t j = 0; j < w; ++j) {
      const int64_t i0 = std::max<int64_t>(i - r, 0), i1 = std::min<int64_t>(i + r, h - 1);
      const int64_t j0 = std::max<int64_t>(j - r, 0), j1 = std::min<int64_t>(j + r, w - 1);
      if (i0 != last_i0 || i1 != last_i1 || j0 != last_j0 || j1 != last_j1) {
        int64_t best = i0 * w + j0;
        for (int64_t y = i0; y <= i1; ++y) {
          for (int64_t x = j0; x <= j1; ++x) {
            if (a[y * w + x] > a[best]) best = y * w + x;
          }
        }
        last_i0 = i0, last_i1 = i1, last_j0 = j0, last_j1 = j1, last = best;
      }
      arg[static_cast<size_t>(i * w + j)] = last;
    }
  }
  return arg;
}

struct Reference {
  std::vector<float> out;     // NCHW
  std::vector<float> grad_a;  // NCHW
};

// a and grad_out in NCHW.
Reference RefDilate(const Dims& d, const std::vector<float>& a, int64_t r,
                    const std::vector<float>& grad_out) {
  const int64_t n = d.height * d.width;
  Reference ref{std::vector<float>(a.size()), std::vector<float>(a.size(), 0.0f)};
  for (int64_t item = 0; item < d.batch * d.channels; ++item) {
    const float* plane = a.data() + item * n;
    const std::vector<int64_t> arg = RefArgmaxPlane(plane, d.height, d.width, r);
    // partial[k * W + j]: the seeds of column j whose arg-max is in row k; column[k * W + j]:
    // that arg-max's column (the same for all of them), -1 while none arrived.
    std::vector<float> partial(static_cast<size_t>(n), 0.0f);
    std::vector<int64_t> column(static_cast<size_t>(n), -1);
    for (int64_t q = 0; q < n; ++q) {
      const int64_t p = arg[static_cast<size_t>(q)];
      ref.out[static_cast<size_t>(item * n + q)] = plane[p];
      const int64_t k = p / d.width, j = q % d.width;
      partial[static_cast<size_t>(k * d.width + j)] += grad_out[static_cast<size_t>(item * n + q)];
      column[static_cast<size_t>(k * d.width + j)] = p % d.width;
    }
    for (int64_t kj = 0; kj < n; ++kj) {
      const int64_t c = column[static_cast<size_t>(kj)];
      if (c < 0) continue;
      const int64_t k = kj / d.width;
      ref.grad_a[static_cast<size_t>(item * n + k * d.width + c)] +=
          partial[static_cast<size_t>(kj)];
    }
  }
  return ref;
}

// ---- Layouts and comparison ----------------------------------------------------------------

std::vector<float> ToNhwc(const Dims& d, const std::vector<float>& nchw) {
  std::vector<float> nhwc(nchw.size());
  for (int64_t b = 0; b < d.batch; ++b) {
    for (int64_t c = 0; c < d.channels; ++c) {
      for (int64_t p = 0; p < d.height * d.width; ++p) {
        nhwc[static_cast<size_t>((b * d.height * d.width + p) * d.channels + c)] =
            nchw[static_cast<size_t>((b * d.channels + c) * d.height * d.width + p)];
      }
    }
  }
  return nhwc;
}

std::vector<float> ToNchw(const Dims& d, const std::vector<float>& nhwc) {
  std::vector<float> nchw(nhwc.size());
  for (int64_t b = 0; b < d.batch; ++b) {
    for (int64_t c = 0; c < d.channels; ++c) {
      for (int64_t p = 0; p < d.height * d.width; ++p) {
        nchw[static_cast<size_t>((b * d.channels + c) * d.height * d.width + p)] =
            nhwc[static_cast<size_t>((b * d.height * d.width + p) * d.channels + c)];
      }
    }
  }
  return nchw;
}

uint32_t Bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

// Bitwise equality of two NCHW tensors; names the first differing element.
::testing::AssertionResult SameBits(const Dims& d, const std::vector<float>& expected,
                                    const std::vector<float>& actual) {
  if (expected.size() != actual.size()) return ::testing::AssertionFailure() << "size differs";
  int64_t mismatches = 0, first = -1;
  for (size_t k = 0; k < expected.size(); ++k) {
    if (Bits(expected[k]) != Bits(actual[k])) {
      if (first < 0) first = static_cast<int64_t>(k);
      ++mismatches;
    }
  }
  if (mismatches == 0) return ::testing::AssertionSuccess();
  const int64_t n = d.height * d.width;
  std::ostringstream where;
  where << mismatches << " element(s) differ; first at (b, c, i, j) = (" << first / n / d.channels
        << ", " << first / n % d.channels << ", " << first % n / d.width << ", " << first % d.width
        << "): expected " << expected[static_cast<size_t>(first)] << ", got "
        << actual[static_cast<size_t>(first)];
  return ::testing::AssertionFailure() << where.str();
}

// The library's forward and backward in `layout`, inputs and outputs in NCHW. The outputs are
// filled with a sentinel first, so every element must be written.
Reference RunLibrary(const Dims& d, const std::vector<float>& a, int32_t r,
                     const std::vector<float>& grad_out, lol::Layout layout, int32_t threads) {
  const bool nhwc = layout == lol::Layout::nhwc;
  const std::vector<float> in = nhwc ? ToNhwc(d, a) : a;
  const std::vector<float> seed = nhwc ? ToNhwc(d, grad_out) : grad_out;
  std::vector<float> out(a.size(), 12345.0f), grad(a.size(), -6789.0f);
  const lol::Shape shape = MakeShape(d, layout);
  lol::dilate(shape, in.data(), r, out.data(), threads);
  lol::dilate_backward(shape, in.data(), r, seed.data(), grad.data(), threads);
  if (nhwc) return {ToNchw(d, out), ToNchw(d, grad)};
  return {out, grad};
}

// ---- Data ----------------------------------------------------------------------------------

enum class Kind {
  random,       // uniform in [-1, 1]
  small_ints,   // 0..3: many ties
  all_equal,    // one value per plane
  neg_inf,      // mostly -inf, else -1..-3: whole windows of -inf, and ties among them
  all_neg_inf,  // every element -inf
  large_neg,    // -FLT_MAX, -1e38, -3e38 and a few -inf
  signed_zero,  // -0 and +0 (equal under <, different bits)
  mostly_zero,  // +0 but for whole rows of values and a few -0 (E's flat parts and its edges)
};

const char* KindName(Kind k) {
  switch (k) {
    case Kind::random:
      return "random";
    case Kind::small_ints:
      return "small_ints";
    case Kind::all_equal:
      return "all_equal";
    case Kind::neg_inf:
      return "neg_inf";
    case Kind::all_neg_inf:
      return "all_neg_inf";
    case Kind::large_neg:
      return "large_neg";
    case Kind::signed_zero:
      return "signed_zero";
    case Kind::mostly_zero:
      return "mostly_zero";
  }
  return "?";
}

std::vector<float> MakeData(const Dims& d, Kind kind, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::uniform_int_distribution<int> pick(0, 3);
  std::uniform_int_distribution<int> percent(0, 99);
  const float lowest = std::numeric_limits<float>::lowest();
  std::vector<float> a(static_cast<size_t>(Count(d)));
  const int64_t n = d.height * d.width;
  for (size_t k = 0; k < a.size(); ++k) {
    switch (kind) {
      case Kind::random:
        a[k] = uniform(rng);
        break;
      case Kind::small_ints:
        a[k] = static_cast<float>(pick(rng));
        break;
      case Kind::all_equal:
        a[k] = (k / static_cast<size_t>(n)) % 2 == 0 ? 2.5f : -7.0f;
        break;
      case Kind::neg_inf:
        a[k] = percent(rng) < 85 ? -kInf : -static_cast<float>(1 + pick(rng) % 3);
        break;
      case Kind::all_neg_inf:
        a[k] = -kInf;
        break;
      case Kind::large_neg: {
        const float values[4] = {lowest, -1e38f, -3e38f, -kInf};
        a[k] = values[pick(rng)];
        break;
      }
      case Kind::signed_zero:
        a[k] = pick(rng) % 2 == 0 ? -0.0f : 0.0f;
        break;
      case Kind::mostly_zero: {
        const int64_t row = static_cast<int64_t>(k) / d.width;
        const int p = percent(rng);
        a[k] = row % 5 == 2 && p < 30 ? uniform(rng) : p < 1 ? -0.0f : 0.0f;
        break;
      }
    }
  }
  return a;
}

// Seeds of varied magnitudes (float sums depend on their order), with some zeros of both signs.
std::vector<float> MakeSeed(const Dims& d, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::uniform_int_distribution<int> exponent(-10, 10);
  std::uniform_int_distribution<int> percent(0, 99);
  std::vector<float> g(static_cast<size_t>(Count(d)));
  for (float& v : g) {
    const int p = percent(rng);
    v = p < 5 ? 0.0f : p < 10 ? -0.0f : std::ldexp(uniform(rng), exponent(rng));
  }
  return g;
}

std::vector<int32_t> RadiiFor(const Dims& d) {
  const int32_t m = static_cast<int32_t>(std::max(d.height, d.width));
  // 1 .. 15 and 16: AVX-512's row pass in registers, whose windows double up to 2, 4, 8 and 16
  // taps (dilate_rows_in_registers), and the first radius beyond it.
  std::vector<int32_t> radii = {0,  1,  2,  3,  4,  5,  6,     7, 8,     9,         10,
                                11, 12, 13, 14, 15, 16, m - 1, m, m + 3, kMaxRadius};
  // Around m / 2 a window reaches one end of the row or column or both (2r >= n - 1), where van
  // Herk has a sweep of its own (van_herk_group_wide).
  for (const int32_t r : {(m - 3) / 2, (m - 1) / 2, m / 2, (m + 1) / 2, 3 * m / 4, m - 2}) {
    if (r >= 0) radii.push_back(r);
  }
  std::sort(radii.begin(), radii.end());
  radii.erase(std::unique(radii.begin(), radii.end()), radii.end());
  return radii;
}

// ---- The sweep: sizes x data x radii x layouts x thread counts ------------------------------

struct SweepCase {
  Dims dims;
  Kind kind;
};

void PrintTo(const SweepCase& c, std::ostream* os) {
  *os << "(" << c.dims.batch << ", " << c.dims.channels << ", " << c.dims.height << ", "
      << c.dims.width << ") " << KindName(c.kind);
}

class DilateSweep : public ::testing::TestWithParam<SweepCase> {};

TEST_P(DilateSweep, MatchesBruteForceBitwise) {
  const Dims& d = GetParam().dims;
  const Kind kind = GetParam().kind;
  const uint32_t seed = static_cast<uint32_t>(d.batch * 1000003 + d.channels * 10007 +
                                              d.height * 101 + d.width + static_cast<int>(kind));
  const std::vector<float> a = MakeData(d, kind, seed);
  const std::vector<float> grad_out = MakeSeed(d, seed + 1);
  const int64_t n = d.height * d.width;
  // Threads share out whole planes, and a single-channel NHWC tensor is used in place like NCHW:
  // with one plane every (layout, thread count) runs the same code, so two runs suffice: NCHW on
  // one thread, NHWC on all cores. With several planes, the random and small-integer data also
  // run every other (layout, thread count), at a radius of each path: copy, direct, van Herk, and
  // the whole plane.
  struct Run {
    lol::Layout layout;
    int32_t threads;
  };
  const std::vector<Run> two_runs = {{lol::Layout::nchw, 1}, {lol::Layout::nhwc, 0}};
  std::vector<Run> all_runs;
  for (const lol::Layout layout : {lol::Layout::nchw, lol::Layout::nhwc}) {
    for (const int32_t threads : {1, 2, 3, 0})
      all_runs.push_back({layout, threads});
  }
  const bool sweep_threads =
      d.batch * d.channels > 1 && (kind == Kind::random || kind == Kind::small_ints);
  for (const int32_t r : RadiiFor(d)) {
    SCOPED_TRACE("radius " + std::to_string(r));
    const Reference ref = RefDilate(d, a, r, grad_out);
    if (r >= std::max(d.height, d.width) - 1) {
      // Every window is the whole plane: the plane's maximum everywhere.
      for (int64_t item = 0; item < d.batch * d.channels; ++item) {
        const float top = *std::max_element(a.begin() + item * n, a.begin() + (item + 1) * n);
        for (int64_t p = 0; p < n; ++p) {
          ASSERT_EQ(ref.out[static_cast<size_t>(item * n + p)], top);
        }
      }
    }
    const bool every_run = sweep_threads && (r == 0 || r == 2 || r == 5 || r == kMaxRadius);
    for (const Run& run : every_run ? all_runs : two_runs) {
      SCOPED_TRACE(std::string(run.layout == lol::Layout::nchw ? "nchw" : "nhwc") + ", threads " +
                   std::to_string(run.threads));
      const Reference got = RunLibrary(d, a, r, grad_out, run.layout, run.threads);
      ASSERT_TRUE(SameBits(d, ref.out, got.out)) << "forward";
      ASSERT_TRUE(SameBits(d, ref.grad_a, got.grad_a)) << "backward";
    }
  }
}

std::vector<SweepCase> SweepCases() {
  // Widths 1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 33, 65: vector bodies and scalar tails; 80,
  // 96, 100 and 129, rows of 5, 6, 7 and 9 vectors of 16 (the last of 4 floats in 100, of 1 in
  // 129): AVX-512's in-register row pass takes 4 at a time with the vectors beside them, then the
  // last 1 to 4.
  const std::vector<Dims> small = {
      {1, 1, 1, 1},   {1, 1, 1, 7},   {1, 1, 7, 1},  {1, 1, 2, 2},  {1, 1, 5, 3},  {1, 1, 3, 5},
      {1, 1, 1, 65},  {1, 1, 65, 1},  {1, 1, 2, 33}, {1, 1, 33, 2}, {1, 1, 4, 65}, {1, 1, 65, 4},
      {1, 1, 17, 33}, {1, 1, 31, 15}, {1, 1, 9, 17}, {1, 1, 16, 8}, {2, 3, 5, 3},  {2, 3, 17, 33},
      {2, 3, 15, 31}, {2, 2, 6, 16},  {3, 2, 7, 1},  {1, 5, 1, 9},  {1, 1, 3, 80}, {1, 1, 4, 129},
      {1, 1, 5, 96},  {1, 1, 4, 100}};
  const Kind all_kinds[] = {Kind::random,      Kind::small_ints,  Kind::all_equal,
                            Kind::neg_inf,     Kind::all_neg_inf, Kind::large_neg,
                            Kind::signed_zero, Kind::mostly_zero};
  // The two large planes (the reference's cost grows with r^2) with the kinds that matter most.
  const std::vector<Dims> large = {{1, 1, 63, 65}, {1, 1, 64, 64}};
  const Kind large_kinds[] = {Kind::random, Kind::small_ints, Kind::neg_inf, Kind::large_neg,
                              Kind::mostly_zero};
  // Wide planes (>= 512 columns) switch from the direct scan to van Herk at a larger radius.
  const std::vector<Dims> wide = {{1, 1, 5, 517}, {1, 1, 18, 520}};
  const Kind wide_kinds[] = {Kind::random, Kind::small_ints, Kind::signed_zero, Kind::mostly_zero};
  std::vector<SweepCase> cases;
  for (const Dims& d : wide) {
    for (const Kind k : wide_kinds)
      cases.push_back({d, k});
  }
  for (const Dims& d : small) {
    for (const Kind k : all_kinds)
      cases.push_back({d, k});
  }
  for (const Dims& d : large) {
    for (const Kind k : large_kinds)
      cases.push_back({d, k});
  }
  return cases;
}

std::string SweepName(const ::testing::TestParamInfo<SweepCase>& info) {
  const Dims& d = info.param.dims;
  return "B" + std::to_string(d.batch) + "C" + std::to_string(d.channels) + "H" +
         std::to_string(d.height) + "W" + std::to_string(d.width) + "_" + KindName(info.param.kind);
}

INSTANTIATE_TEST_SUITE_P(Dilate, DilateSweep, ::testing::ValuesIn(SweepCases()), SweepName);

// The library's forward and backward (NCHW, one thread) against the reference, bit for bit, on
// the data a (named `label` in failures) at each radius.
void ExpectBitwiseOnData(const Dims& d, const std::vector<float>& a, const std::string& label,
                         uint32_t seed, const std::vector<int32_t>& radii) {
  const std::vector<float> grad_out = MakeSeed(d, seed);
  for (const int32_t r : radii) {
    SCOPED_TRACE(std::to_string(d.height) + " x " + std::to_string(d.width) + ", " + label +
                 ", radius " + std::to_string(r));
    const Reference ref = RefDilate(d, a, r, grad_out);
    const Reference got = RunLibrary(d, a, r, grad_out, lol::Layout::nchw, 1);
    ASSERT_TRUE(SameBits(d, ref.out, got.out)) << "forward";
    ASSERT_TRUE(SameBits(d, ref.grad_a, got.grad_a)) << "backward";
  }
}

// The same on data of `kind`.
void ExpectBitwiseAtRadii(const Dims& d, Kind kind, uint32_t seed,
                          const std::vector<int32_t>& radii) {
  ExpectBitwiseOnData(d, MakeData(d, kind, seed), KindName(kind), seed + 1, radii);
}

// Planes of 2^17 pixels or more dilate without indices rolling, row by row (kRollingMinPixels in
// src/kernels/kernel_table.hpp), at every radius whose passes are both direct (up to 2, and up
// to 4 on planes 512 or more wide), and on AVX-512 at r = 1 only (kRollingMaxRadiusInRegisters:
// from r = 2 the row pass in registers, then the direct column pass over the whole plane). The
// sweep's planes are smaller, so these have their own test: forward and backward (which takes the
// indexed path) against the reference, bit for bit.
TEST(DilateRolling, LargePlanesMatchBruteForceBitwise) {
  const Dims planes[] = {{1, 1, 363, 363}, {1, 1, 130, 1031}, {2, 1, 257, 513}};
  for (const Dims& d : planes) {
    for (const Kind kind : {Kind::random, Kind::signed_zero, Kind::neg_inf, Kind::small_ints}) {
      ExpectBitwiseAtRadii(
          d, kind, static_cast<uint32_t>(d.height * 7919 + d.width + static_cast<int>(kind)),
          {1, 2, 3, 4, 5, 6});
    }
  }
}

// On AVX-512, rows without indices stream through registers for 16 <= r <= 63
// (dilate_rows_streaming: windows of 33 to 63 taps double to 32, of 65 to 127 to 64) when they
// have more vectors than the pass's lag in steps: 5 vectors at r = 16, 6 at r = 17 .. 32, 7 at
// r = 33 .. 48, 8 beyond. Rows of 256 + 44 (a last vector of 12), 1029 (of 5), 256 and 128 (whole
// vectors), 200 (of 8), 65, 81, 97 and 113 (the narrowest at each lag, a last vector of 1) and 84
// (Atari's frames, of 4); radii on both sides of 16, 31/32 and 63; 20 rows, where the column pass
// is van Herk and the row maxima are padded.
TEST(DilateStreaming, WideRowsMatchBruteForceBitwise) {
  const Dims planes[] = {{2, 1, 4, 300}, {1, 1, 3, 1029}, {1, 1, 5, 256}, {1, 1, 20, 300},
                         {1, 1, 4, 113}, {1, 1, 3, 128},  {1, 1, 6, 200}, {1, 1, 5, 65},
                         {1, 1, 4, 81},  {1, 1, 6, 84},   {1, 1, 3, 97}};
  for (const Dims& d : planes) {
    for (const Kind kind :
         {Kind::random, Kind::small_ints, Kind::signed_zero, Kind::neg_inf, Kind::mostly_zero}) {
      ExpectBitwiseAtRadii(
          d, kind, static_cast<uint32_t>(d.height * 6151 + d.width + static_cast<int>(kind)),
          {15, 16, 17, 24, 31, 32, 33, 40, 47, 48, 62, 63, 64, 127, 128});
    }
  }
}

// The streamed row pass runs the rows of a plane as one stream, each row after ceil(r / 16)
// vectors of -inf, and makes a row's last outputs while the next row's first vectors come in.
// Small values with one spike, at the first column of row 1 or at its last: a window that reached
// from row 0's end into row 1, or from row 1's end into row 2, would carry the spike to columns
// where no window of its own row holds it (the plane's windows span every row, so any column
// that one row's row maxima wrongly hold shows in the output). Rows of 256 (no lanes of -inf
// after the last vector), 65, 84, 113, 257 and 300, in both modes of the pass.
TEST(DilateStreaming, RowsStayApartInTheStream) {
  const Dims planes[] = {{1, 1, 6, 256}, {1, 1, 5, 65},  {1, 1, 5, 84},   {1, 1, 4, 113},
                         {1, 1, 5, 257}, {1, 1, 4, 300}, {1, 1, 3, 87382}};
  for (const Dims& d : planes) {
    for (const bool at_start : {true, false}) {
      std::vector<float> a = MakeData(d, Kind::random, static_cast<uint32_t>(d.width));
      a[static_cast<size_t>(d.width + (at_start ? 0 : d.width - 1))] = 10.0f;
      ExpectBitwiseOnData(d, a, at_start ? "spike at row 1's start" : "spike at row 1's end", 0,
                          {16, 17, 31, 32, 33, 47, 48, 49, 63});
    }
  }
}

// On planes of 2^18 pixels or more (kStreamingShiftsMinPixels) the streamed row pass makes its
// windows of 4 by in-vector shifts, not by loads of the row: three rows of 87,382 (a last vector
// of 6), so that the reference's cost stays small.
TEST(DilateStreaming, LargePlanesMatchBruteForceBitwise) {
  const Dims d{1, 1, 3, 87382};
  for (const Kind kind : {Kind::random, Kind::signed_zero, Kind::neg_inf}) {
    ExpectBitwiseAtRadii(d, kind, 29 + static_cast<uint32_t>(kind), {16, 32, 33, 48, 63});
  }
}

// On AVX-512, rows of four vectors (49 to 64 wide) without indices take r >= 32, where every
// window reaches an end of its row, from in-vector prefix and suffix maxima
// (dilate_rows_wide_four): at r = 32 as they are, beyond it through permutes and blends. Rows of
// 49 (a last vector of 1), 50, 57, 63 and 64; r from 31 (van Herk on the transposed plane) to 64
// and beyond (clipped to w - 1); 12 rows, where the column pass is van Herk too.
TEST(DilateWideFour, RowsOfFourVectorsMatchBruteForceBitwise) {
  const Dims planes[] = {{1, 1, 3, 49}, {2, 1, 2, 50}, {1, 1, 3, 57},
                         {1, 1, 2, 63}, {1, 1, 3, 64}, {1, 2, 12, 64}};
  for (const Dims& d : planes) {
    for (const Kind kind : {Kind::random, Kind::small_ints, Kind::signed_zero, Kind::neg_inf,
                            Kind::all_neg_inf, Kind::mostly_zero}) {
      ExpectBitwiseAtRadii(
          d, kind, static_cast<uint32_t>(d.height * 4409 + d.width + static_cast<int>(kind)),
          {31, 32, 33, 40, 47, 48, 49, 56, 62, 63, 64, 70});
    }
  }
  // Planes whose rows all rise to their last column, or all fall from their first, so that each
  // window's maximum is at one of its ends and every lane of P and S differs from its neighbours:
  // a lane taken one column off gives another value.
  for (const Dims& d : planes) {
    for (const bool rising : {true, false}) {
      std::vector<float> a(static_cast<size_t>(Count(d)));
      for (size_t k = 0; k < a.size(); ++k) {
        const int64_t row = static_cast<int64_t>(k) / d.width;
        const int64_t column = static_cast<int64_t>(k) % d.width;
        a[k] = static_cast<float>(rising ? column : d.width - column) +
               0.25f * static_cast<float>(row % d.height);
      }
      ExpectBitwiseOnData(d, a, rising ? "rising" : "falling", 5, {32, 33, 40, 47, 48, 62, 63});
    }
  }
}

// Planes of 2^20 pixels or more (and 512 or more wide) roll their direct scans up to r = 5
// (kDirectMaxRadiusValuesHuge; on AVX-512 r = 1 only, with the direct column pass up to r = 5),
// and van Herk takes over from r = 6; with indices (the backward's forward pass) the direct scans
// run up to r = 7, with unrolled windows of 15 taps.
TEST(DilateRolling, HugePlanesMatchBruteForceBitwise) {
  const Dims d{1, 1, 1024, 1025};
  for (const Kind kind : {Kind::random, Kind::signed_zero})
    ExpectBitwiseAtRadii(d, kind, 17 + static_cast<uint32_t>(kind), {1, 2, 5, 6, 7, 8});
}

// The loss's vanish seeds are zero away from prev's edges. Up to r = 6 the backward gathers,
// unless fewer than (2r + 1) / 45 of the seeds are nonzero; then, and at every r beyond, it
// scatters the nonzero seeds (seeds_sparse() in src/kernels/dilate_kernels.inl). Seeds dense;
// nonzero at random at about 8 % (over the limit at r = 1, 6.7 %, under it from r = 2, 11 %)
// and at 0.5 % (under it at every r); nonzero in patches only (clustered, like the loss's, under
// it at every r); the zeros a mix of +0 and -0: the same bits as the reference on both paths.
TEST(DilateBackwardSparse, MostlyZeroSeedsMatchBruteForceBitwise) {
  enum class Seeds { dense, random_8, patches, random_half };
  const Dims planes[] = {{1, 1, 64, 64}, {2, 1, 37, 53}, {1, 1, 9, 131}};
  for (const Dims& d : planes) {
    const uint32_t seed = static_cast<uint32_t>(d.height * 31 + d.width);
    const std::vector<float> a = MakeData(d, Kind::small_ints, seed);
    for (const Seeds kind : {Seeds::dense, Seeds::random_8, Seeds::patches, Seeds::random_half}) {
      std::vector<float> grad_out = MakeSeed(d, seed + 1);  // 10 % zeros
      std::mt19937 rng(seed + 2);
      std::uniform_int_distribution<int> per_mille(0, 999);
      for (size_t p = 0; p < grad_out.size() && kind != Seeds::dense; ++p) {
        const int64_t j = static_cast<int64_t>(p) % d.width, i = static_cast<int64_t>(p) / d.width;
        const bool keep = kind == Seeds::random_8  ? per_mille(rng) < 90
                          : kind == Seeds::patches ? i % 23 < 3 && j % 29 < 5
                                                   : per_mille(rng) < 5;
        if (!keep) grad_out[p] = per_mille(rng) < 500 ? 0.0f : -0.0f;
      }
      int64_t nonzero = 0;
      for (const float g : grad_out)
        nonzero += g != 0.0f ? 1 : 0;
      const double fraction = static_cast<double>(nonzero) / static_cast<double>(Count(d));
      if (kind == Seeds::random_8) {  // the premise: between the limits at r = 1 and r = 2
        ASSERT_GT(fraction, 3.0 / 45) << d.height << " x " << d.width;
        ASSERT_LT(fraction, 5.0 / 45) << d.height << " x " << d.width;
      }
      if (kind == Seeds::patches) {
        ASSERT_LT(fraction, 3.0 / 45) << d.height << " x " << d.width;
      }
      for (const int32_t r : {1, 2, 4, 6, 7, 8, 12, 40}) {
        SCOPED_TRACE(std::to_string(d.height) + " x " + std::to_string(d.width) + ", " +
                     std::to_string(fraction) + " nonzero, radius " + std::to_string(r));
        const Reference ref = RefDilate(d, a, r, grad_out);
        const Reference got = RunLibrary(d, a, r, grad_out, lol::Layout::nchw, 1);
        ASSERT_TRUE(SameBits(d, ref.grad_a, got.grad_a)) << "backward";
      }
    }
  }
}

// A NaN seed is nonzero: it reaches its arg-max whether the backward gathers or lists the nonzero
// seeds (on AVX2 and AVX-512, xsimd's "not equal to zero" is false for NaN: the nonzero lanes are
// found from "equal to zero" instead). NaN seeds alone among zeros, dense and sparse, at radii of
// both paths.
TEST(DilateBackwardSparse, NaNSeedsAmongZerosReachTheGradient) {
  const Dims d{1, 1, 40, 48};
  const std::vector<float> a = MakeData(d, Kind::small_ints, 5);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const int64_t every : {1, 97}) {  // every seed NaN, or one in 97
    std::vector<float> grad_out(static_cast<size_t>(Count(d)), 0.0f);
    for (size_t p = 0; p < grad_out.size(); p += static_cast<size_t>(every))
      grad_out[p] = nan;
    for (const int32_t r : {1, 4, 8}) {
      SCOPED_TRACE("a NaN every " + std::to_string(every) + ", radius " + std::to_string(r));
      const Reference ref = RefDilate(d, a, r, grad_out);
      const Reference got = RunLibrary(d, a, r, grad_out, lol::Layout::nchw, 1);
      int64_t nans = 0;
      for (const float g : ref.grad_a)
        nans += std::isnan(g) ? 1 : 0;
      ASSERT_GT(nans, 0);
      for (size_t p = 0; p < ref.grad_a.size(); ++p)
        ASSERT_EQ(std::isnan(ref.grad_a[p]), std::isnan(got.grad_a[p])) << "pixel " << p;
    }
  }
}

// ---- Hand-made planes ----------------------------------------------------------------------

std::vector<float> Dilate1(const std::vector<float>& a, int64_t h, int64_t w, int32_t r) {
  std::vector<float> out(a.size(), 99.0f);
  lol::dilate(MakeShape({1, 1, h, w}, lol::Layout::nchw), a.data(), r, out.data(), 1);
  return out;
}

std::vector<float> Backward1(const std::vector<float>& a, int64_t h, int64_t w, int32_t r,
                             const std::vector<float>& g) {
  std::vector<float> grad(a.size(), 99.0f);
  lol::dilate_backward(MakeShape({1, 1, h, w}, lol::Layout::nchw), a.data(), r, g.data(),
                       grad.data(), 1);
  return grad;
}

TEST(DilateTieRule, TwoMaximaInDifferentRowsAndColumns) {
  // 5 at (0, 1) and at (1, 0): (0, 1) is lexicographically first, though its column is later.
  const std::vector<float> a = {0, 5, 0,  //
                                5, 0, 0,  //
                                0, 0, 0};
  std::vector<float> one_hot(9, 0.0f);
  one_hot[4] = 1.0f;  // the centre, whose window is the whole plane
  EXPECT_EQ(Backward1(a, 3, 3, 1, one_hot), (std::vector<float>{0, 1, 0, 0, 0, 0, 0, 0, 0}));

  // All ones: (0, 1) wins the six windows that hold it; (2, 0) and (2, 1) see only (1, 0); the
  // all-zero window of (2, 2) goes to its first element, (1, 1).
  EXPECT_EQ(Dilate1(a, 3, 3, 1), (std::vector<float>{5, 5, 5, 5, 5, 5, 5, 5, 0}));
  const std::vector<float> ones(9, 1.0f);
  EXPECT_EQ(Backward1(a, 3, 3, 1, ones), (std::vector<float>{0, 6, 0, 2, 1, 0, 0, 0, 0}));

  // A radius covering the plane: everything to (0, 1).
  for (const int32_t r : {2, 3, 100, kMaxRadius}) {
    SCOPED_TRACE(r);
    EXPECT_EQ(Dilate1(a, 3, 3, r), std::vector<float>(9, 5.0f));
    EXPECT_EQ(Backward1(a, 3, 3, r, ones), (std::vector<float>{0, 9, 0, 0, 0, 0, 0, 0, 0}));
  }
}

TEST(DilateTieRule, TwoMaximaInOneRow) {
  const std::vector<float> a = {0, 0, 0,  //
                                7, 0, 7,  //
                                0, 0, 0};
  std::vector<float> one_hot(9, 0.0f);
  one_hot[4] = 1.0f;
  EXPECT_EQ(Backward1(a, 3, 3, 1, one_hot), (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 0, 0}));
  // Columns 0 and 1 see (1, 0); column 2 sees only (1, 2).
  const std::vector<float> ones(9, 1.0f);
  EXPECT_EQ(Backward1(a, 3, 3, 1, ones), (std::vector<float>{0, 0, 0, 6, 0, 3, 0, 0, 0}));
}

TEST(DilateTieRule, TwoMaximaInOneColumn) {
  const std::vector<float> a = {0, 0, 4,  //
                                0, 0, 0,  //
                                0, 0, 4};
  std::vector<float> one_hot(9, 0.0f);
  one_hot[4] = 1.0f;
  EXPECT_EQ(Backward1(a, 3, 3, 1, one_hot), (std::vector<float>{0, 0, 1, 0, 0, 0, 0, 0, 0}));
  // (0, 1), (0, 2), (1, 1), (1, 2) see (0, 2); (2, 1), (2, 2) only (2, 2); the all-zero windows
  // of column 0 go to their first elements: (0, 0) for rows 0 and 1, (1, 0) for row 2.
  const std::vector<float> ones(9, 1.0f);
  EXPECT_EQ(Backward1(a, 3, 3, 1, ones), (std::vector<float>{2, 0, 4, 1, 0, 0, 0, 0, 2}));
}

TEST(DilateTieRule, NegativeInfinityTiesGoToTheWindowsFirstElement) {
  // Every window is all -inf: each gradient stays on the window's top-left element.
  for (const int32_t r : {1, 2, 3, 4, 5}) {
    SCOPED_TRACE(r);
    const int64_t h = 6, w = 11;
    const std::vector<float> a(static_cast<size_t>(h * w), -kInf);
    const std::vector<float> ones(a.size(), 1.0f);
    EXPECT_EQ(Dilate1(a, h, w, r), a);
    std::vector<float> expected(a.size(), 0.0f);
    for (int64_t i = 0; i < h; ++i) {
      for (int64_t j = 0; j < w; ++j) {
        expected[static_cast<size_t>(std::max<int64_t>(i - r, 0) * w +
                                     std::max<int64_t>(j - r, 0))] += 1.0f;
      }
    }
    EXPECT_EQ(Backward1(a, h, w, r, ones), expected);
  }
}

TEST(DilateBasics, RadiusZeroIsTheIdentity) {
  const Dims d{2, 3, 5, 17};
  const std::vector<float> a = MakeData(d, Kind::random, 7);
  const std::vector<float> g = MakeSeed(d, 8);
  for (const lol::Layout layout : {lol::Layout::nchw, lol::Layout::nhwc}) {
    std::vector<float> out(a.size()), grad(a.size());
    lol::dilate(MakeShape(d, layout), a.data(), 0, out.data());
    lol::dilate_backward(MakeShape(d, layout), a.data(), 0, g.data(), grad.data());
    EXPECT_EQ(out, a);
    EXPECT_EQ(grad, g);
  }
}

TEST(DilateBasics, InputsAreNotModified) {
  const Dims d{2, 3, 9, 13};
  const std::vector<float> a = MakeData(d, Kind::small_ints, 3);
  const std::vector<float> g = MakeSeed(d, 4);
  for (const lol::Layout layout : {lol::Layout::nchw, lol::Layout::nhwc}) {
    for (const int32_t r : {2, 5}) {
      std::vector<float> a_copy = a, g_copy = g, out(a.size()), grad(a.size());
      lol::dilate(MakeShape(d, layout), a_copy.data(), r, out.data());
      lol::dilate_backward(MakeShape(d, layout), a_copy.data(), r, g_copy.data(), grad.data());
      EXPECT_EQ(a_copy, a);
      EXPECT_EQ(g_copy, g);
    }
  }
}

// ---- Errors --------------------------------------------------------------------------------

template <class F>
void ExpectStatus(lol::Status status, F&& call) {
  try {
    call();
    ADD_FAILURE() << "no lol::Error thrown";
  } catch (const lol::Error& e) {
    EXPECT_EQ(e.status(), status) << e.what();
  }
}

TEST(DilateErrors, NegativeRadiusIsInvalid) {
  const lol::Shape s = MakeShape({1, 1, 4, 4}, lol::Layout::nchw);
  std::vector<float> a(16, 1.0f), g(16, 1.0f), out(16), grad(16);
  for (const int32_t r : {-1, std::numeric_limits<int32_t>::min()}) {
    SCOPED_TRACE(r);
    ExpectStatus(lol::Status::invalid_argument, [&] { lol::dilate(s, a.data(), r, out.data()); });
    ExpectStatus(lol::Status::invalid_argument,
                 [&] { lol::dilate_backward(s, a.data(), r, g.data(), grad.data()); });
  }
}

TEST(DilateErrors, NullPointersAreInvalid) {
  const lol::Shape s = MakeShape({1, 1, 4, 4}, lol::Layout::nchw);
  std::vector<float> a(16, 1.0f), g(16, 1.0f), out(16), grad(16);
  ExpectStatus(lol::Status::invalid_argument, [&] { lol::dilate(s, nullptr, 1, out.data()); });
  ExpectStatus(lol::Status::invalid_argument, [&] { lol::dilate(s, a.data(), 1, nullptr); });
  ExpectStatus(lol::Status::invalid_argument,
               [&] { lol::dilate_backward(s, nullptr, 1, g.data(), grad.data()); });
  ExpectStatus(lol::Status::invalid_argument,
               [&] { lol::dilate_backward(s, a.data(), 1, nullptr, grad.data()); });
  ExpectStatus(lol::Status::invalid_argument,
               [&] { lol::dilate_backward(s, a.data(), 1, g.data(), nullptr); });
}

TEST(DilateErrors, NegativeThreadCountAndInPlaceAreInvalid) {
  const lol::Shape s = MakeShape({1, 1, 4, 4}, lol::Layout::nchw);
  std::vector<float> a(16, 1.0f), g(16, 1.0f), out(16), grad(16);
  ExpectStatus(lol::Status::invalid_argument, [&] { lol::dilate(s, a.data(), 1, out.data(), -1); });
  ExpectStatus(lol::Status::invalid_argument,
               [&] { lol::dilate_backward(s, a.data(), 1, g.data(), grad.data(), -1); });
  ExpectStatus(lol::Status::invalid_argument, [&] { lol::dilate(s, a.data(), 1, a.data()); });
  ExpectStatus(lol::Status::invalid_argument,
               [&] { lol::dilate_backward(s, a.data(), 1, g.data(), g.data()); });
}

TEST(DilateErrors, NonPositiveSizesAreShapeErrors) {
  std::vector<float> a(16, 1.0f), g(16, 1.0f), out(16), grad(16);
  for (const Dims& d : {Dims{0, 1, 4, 4}, Dims{1, 0, 4, 4}, Dims{1, 1, 0, 4}, Dims{1, 1, 4, -1}}) {
    const lol::Shape s = MakeShape(d, lol::Layout::nchw);
    ExpectStatus(lol::Status::shape, [&] { lol::dilate(s, a.data(), 1, out.data()); });
    ExpectStatus(lol::Status::shape,
                 [&] { lol::dilate_backward(s, a.data(), 1, g.data(), grad.data()); });
  }
}

}  // namespace
