// The denoiser's network F: hidden_layers x [3x3 conv + bias + conditioning bias, SiLU], then a
// 3x3 conv to out_channels, with its backward pass by hand, clip_grad_norm and AdamW.
//
// Two code paths for the convolutions, picked once per Network in the constructor:
//  - SIMD (AVX-512 when lol::simd_target() is "avx512" and W % 32 == 0, else AVX2 + FMA when
//    the CPU has them and W % 16 == 0): an implicit GEMM straight from a zero-bordered copy of
//    the input (no im2col), register-tiled kernels compiled with function target attributes, so
//    the build stays baseline x86-64. The trainer's 32x32 frames take this path.
//  - Eigen (everything else, and LOL_SIMD=sse2 or scalar): im2col (cin*9, H*W) times the weight
//    matrix (cout, cin*9), one sample at a time, col2im for the input gradient. Eigen alone gets
//    only SSE2 here (about 30 GFLOP/s, ~150 ms for the trainer's batch of 32, vs ~35 ms for
//    AVX-512 and ~55 ms for AVX2 on the 2.1 GHz EPYC this was written on).
// Both compute the same function; they round differently (FMA, summation order), so results
// are bitwise reproducible for a given machine and LOL_SIMD, not across paths.
//
// Parameter layout of params_ (and grads_), in this order:
//   for every hidden layer l = 0 .. hidden_layers-1 (cin = in_channels for l = 0, else hidden;
//   cout = hidden):
//     conv weight  (cout, cin, 3, 3)  row-major, PyTorch's Conv2d layout: [co][ci][ky][kx]
//     conv bias    (cout)
//     cond weight  (cout, cond_dim)   row-major, PyTorch's Linear layout: [co][k]
//     cond bias    (cout)
//   the output convolution (cin = hidden, or in_channels when hidden_layers = 0;
//   cout = out_channels):
//     conv weight  (cout, cin, 3, 3)
//     conv bias    (cout)
// Hidden layer l computes, for sample b, channel co, pixel (y, x):
//   z = sum_{ci,ky,kx} w[co][ci][ky][kx] x[b][ci][y+ky-1][x+kx-1]   (zero padding)
//       + conv_bias[co] + sum_k cond_w[co][k] cond[b][k] + cond_bias[co]
//   x' = SiLU(z) = z sigmoid(z)
// (the two per-channel biases are redundant but both kept, as in a conv followed by an added
// linear embedding).
//
// Initialisation (std::mt19937(seed), uniforms built from its raw 32-bit outputs so the numbers
// are the same with every standard library): conv weights U(-a, a) with a = sqrt(6 / (cin*9))
// (Kaiming-uniform), the output conv's weights 0.1 times that, cond weights U(-0.01, 0.01), all
// biases 0.
//
// backward() adds to grads_ and overwrites grad_input; it can be called more than once after a
// forward() (the cache is not modified). AdamW applies its weight decay to every parameter,
// biases included. No global mutable state: two Networks can run in two threads at once.
#include "network.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>

#include "lol/simd.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace lol_trainer {

namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix>;
using ConstMatrixMap = Eigen::Map<const RowMatrix>;
using VectorMap = Eigen::Map<Eigen::VectorXf>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXf>;
using ArrayMap = Eigen::Map<Eigen::ArrayXf>;
using ConstArrayMap = Eigen::Map<const Eigen::ArrayXf>;

// A float uniform in [0, 1) from the generator's raw output (24 random bits).
float uniform01(std::mt19937& rng) {
  return static_cast<float>(rng() >> 8) * (1.0f / 16777216.0f);
}

void fill_uniform(float* p, size_t n, float bound, std::mt19937& rng) {
  for (size_t i = 0; i < n; ++i)
    p[i] = (2.0f * uniform01(rng) - 1.0f) * bound;
}

// col (cin*9, h*w), row-major: row (ci*3 + ky)*3 + kx holds x[ci] shifted by (ky-1, kx-1), with
// zeros where that falls outside the image.
void im2col(const float* x, int cin, int h, int w, float* col) {
  const size_t hw = static_cast<size_t>(h) * w;
  for (int ci = 0; ci < cin; ++ci) {
    const float* plane = x + ci * hw;
    for (int ky = 0; ky < 3; ++ky) {
      const int dy = ky - 1;
      for (int kx = 0; kx < 3; ++kx) {
        const int dx = kx - 1;
        float* row = col + ((ci * 3 + ky) * 3 + kx) * hw;
        const int x0 = std::max(0, -dx), x1 = std::min(w, w - dx);
        for (int y = 0; y < h; ++y) {
          float* dst = row + static_cast<size_t>(y) * w;
          const int sy = y + dy;
          if (sy < 0 || sy >= h) {
            std::fill(dst, dst + w, 0.0f);
            continue;
          }
          const float* src = plane + static_cast<size_t>(sy) * w + dx;
          for (int xx = 0; xx < x0; ++xx)
            dst[xx] = 0.0f;
          for (int xx = x0; xx < x1; ++xx)
            dst[xx] = src[xx];
          for (int xx = x1; xx < w; ++xx)
            dst[xx] = 0.0f;
        }
      }
    }
  }
}

// The adjoint of im2col: x[ci] (cin, h*w) += every row of col shifted back. x must be zeroed (or
// hold what is to be accumulated onto) by the caller.
void col2im_add(const float* col, int cin, int h, int w, float* x) {
  const size_t hw = static_cast<size_t>(h) * w;
  for (int ci = 0; ci < cin; ++ci) {
    float* plane = x + ci * hw;
    for (int ky = 0; ky < 3; ++ky) {
      const int dy = ky - 1;
      for (int kx = 0; kx < 3; ++kx) {
        const int dx = kx - 1;
        const float* row = col + ((ci * 3 + ky) * 3 + kx) * hw;
        const int x0 = std::max(0, -dx), x1 = std::min(w, w - dx);
        const int y0 = std::max(0, -dy), y1 = std::min(h, h - dy);
        for (int y = y0; y < y1; ++y) {
          const float* src = row + static_cast<size_t>(y) * w;
          float* dst = plane + static_cast<size_t>(y + dy) * w + dx;
          for (int xx = x0; xx < x1; ++xx)
            dst[xx] += src[xx];
        }
      }
    }
  }
}

enum Kernel : int { kEigen = 0, kAvx2 = 1, kAvx512 = 2 };

// One sample's image geometry, and that of its zero-bordered copy (H+2, W+2).
struct Geometry {
  int h, w, wp;      // wp = w + 2
  size_t n, padded;  // h*w, (h+2)*(w+2)
};

Geometry geometry(const NetworkConfig& c) {
  Geometry g;
  g.h = c.height;
  g.w = c.width;
  g.wp = c.width + 2;
  g.n = static_cast<size_t>(c.height) * c.width;
  g.padded = static_cast<size_t>(c.height + 2) * g.wp;
  return g;
}

// The interior of xpad (cin, H+2, W+2) = x (cin, H, W). The border is never written, so it stays
// as allocated: zero.
void pad(const float* x, int cin, const Geometry& g, float* xpad) {
  for (int ci = 0; ci < cin; ++ci) {
    for (int y = 0; y < g.h; ++y) {
      std::memcpy(xpad + ci * g.padded + static_cast<size_t>(y + 1) * g.wp + 1,
                  x + ci * g.n + static_cast<size_t>(y) * g.w, sizeof(float) * g.w);
    }
  }
}

// Packs the (m, k) matrix get(i, j) for the SIMD convolution: blocks of mr rows (the last one
// may be shorter, r rows), each stored k-major, block[j * r + i]; the block of row i0 starts at
// i0 * k.
template <class Get>
void pack(int m, int k, int mr, float* dst, Get get) {
  for (int i0 = 0; i0 < m; i0 += mr) {
    const int r = std::min(mr, m - i0);
    float* block = dst + static_cast<size_t>(i0) * k;
    for (int j = 0; j < k; ++j) {
      for (int i = 0; i < r; ++i)
        block[static_cast<size_t>(j) * r + i] = get(i0 + i, j);
    }
  }
}

#if defined(__x86_64__) || defined(__i386__)
#define LOL_TRAINER_X86 1

// The SIMD convolutions read the zero-bordered input directly (no im2col): for output pixels
// (y, x0 .. x0+kNr) and tap (ky, kx) of input channel ci, the inputs are the kNr consecutive
// floats xpad[ci][y+ky][x0+kx ..], so a W that is a multiple of kNr makes every load a plain
// (unaligned) vector load.
//   conv:        out[i][p] = bias[i] + sum_{ci,tap} a[i][ci*9+tap] xpad[ci][p shifted by tap],
//                a register tile of kMr rows x kNr pixels, weights broadcast;
//   weight_grad: sums[i][k][lane] += sum_p g[i][p] xpad[k's channel][p shifted by k's tap] over
//                the pixels p of that lane, a register tile of kMi rows of g x kKb rows of k;
//                the lanes are added up once per layer, after the last sample.
// The two instruction sets get the same code, written twice (the target attribute is per
// function).
#define LOL_TRAINER_UNROLL _Pragma("GCC unroll 16")

namespace avx512 {

constexpr int kV = 16, kNr = 32, kMr = 8, kMi = 4, kKb = 4;

template <int R>
__attribute__((target("avx512f"))) void conv_rows(const float* a, const float* bias, int cin,
                                                  const float* xpad, const Geometry& g,
                                                  float* out) {
  for (int y = 0; y < g.h; ++y) {
    for (int x0 = 0; x0 < g.w; x0 += kNr) {
      __m512 acc[R][2];
      LOL_TRAINER_UNROLL
      for (int r = 0; r < R; ++r) {
        acc[r][0] = acc[r][1] = bias ? _mm512_set1_ps(bias[r]) : _mm512_setzero_ps();
      }
      const float* ap = a;
      const float* xp = xpad + static_cast<size_t>(y) * g.wp + x0;
      for (int ci = 0; ci < cin; ++ci, xp += g.padded) {
        LOL_TRAINER_UNROLL
        for (int tap = 0; tap < 9; ++tap, ap += R) {
          const float* src = xp + (tap / 3) * g.wp + tap % 3;
          const __m512 b0 = _mm512_loadu_ps(src), b1 = _mm512_loadu_ps(src + kV);
          LOL_TRAINER_UNROLL
          for (int r = 0; r < R; ++r) {
            const __m512 av = _mm512_set1_ps(ap[r]);
            acc[r][0] = _mm512_fmadd_ps(av, b0, acc[r][0]);
            acc[r][1] = _mm512_fmadd_ps(av, b1, acc[r][1]);
          }
        }
      }
      LOL_TRAINER_UNROLL
      for (int r = 0; r < R; ++r) {
        float* dst = out + r * g.n + static_cast<size_t>(y) * g.w + x0;
        _mm512_storeu_ps(dst, acc[r][0]);
        _mm512_storeu_ps(dst + kV, acc[r][1]);
      }
    }
  }
}

template <int MI, int KB>
__attribute__((target("avx512f"))) void weight_grad_tile(const float* grad,
                                                         const float* const* rows,
                                                         const Geometry& g, float* sums,
                                                         size_t sums_row) {
  __m512 acc[MI][KB];
  LOL_TRAINER_UNROLL
  for (int i = 0; i < MI; ++i) {
    LOL_TRAINER_UNROLL
    for (int j = 0; j < KB; ++j)
      acc[i][j] = _mm512_setzero_ps();
  }
  for (int y = 0; y < g.h; ++y) {
    const float* gy = grad + static_cast<size_t>(y) * g.w;
    const size_t py = static_cast<size_t>(y) * g.wp;
    for (int x = 0; x < g.w; x += kV) {
      __m512 gv[MI];
      LOL_TRAINER_UNROLL
      for (int i = 0; i < MI; ++i)
        gv[i] = _mm512_loadu_ps(gy + i * g.n + x);
      LOL_TRAINER_UNROLL
      for (int j = 0; j < KB; ++j) {
        const __m512 b = _mm512_loadu_ps(rows[j] + py + x);
        LOL_TRAINER_UNROLL
        for (int i = 0; i < MI; ++i)
          acc[i][j] = _mm512_fmadd_ps(gv[i], b, acc[i][j]);
      }
    }
  }
  LOL_TRAINER_UNROLL
  for (int i = 0; i < MI; ++i) {
    LOL_TRAINER_UNROLL
    for (int j = 0; j < KB; ++j) {
      float* s = sums + i * sums_row + j * kV;
      _mm512_storeu_ps(s, _mm512_add_ps(_mm512_loadu_ps(s), acc[i][j]));
    }
  }
}

}  // namespace avx512

namespace avx2 {

constexpr int kV = 8, kNr = 16, kMr = 6, kMi = 3, kKb = 4;

template <int R>
__attribute__((target("avx2,fma"))) void conv_rows(const float* a, const float* bias, int cin,
                                                   const float* xpad, const Geometry& g,
                                                   float* out) {
  for (int y = 0; y < g.h; ++y) {
    for (int x0 = 0; x0 < g.w; x0 += kNr) {
      __m256 acc[R][2];
      LOL_TRAINER_UNROLL
      for (int r = 0; r < R; ++r) {
        acc[r][0] = acc[r][1] = bias ? _mm256_set1_ps(bias[r]) : _mm256_setzero_ps();
      }
      const float* ap = a;
      const float* xp = xpad + static_cast<size_t>(y) * g.wp + x0;
      for (int ci = 0; ci < cin; ++ci, xp += g.padded) {
        LOL_TRAINER_UNROLL
        for (int tap = 0; tap < 9; ++tap, ap += R) {
          const float* src = xp + (tap / 3) * g.wp + tap % 3;
          const __m256 b0 = _mm256_loadu_ps(src), b1 = _mm256_loadu_ps(src + kV);
          LOL_TRAINER_UNROLL
          for (int r = 0; r < R; ++r) {
            const __m256 av = _mm256_broadcast_ss(ap + r);
            acc[r][0] = _mm256_fmadd_ps(av, b0, acc[r][0]);
            acc[r][1] = _mm256_fmadd_ps(av, b1, acc[r][1]);
          }
        }
      }
      LOL_TRAINER_UNROLL
      for (int r = 0; r < R; ++r) {
        float* dst = out + r * g.n + static_cast<size_t>(y) * g.w + x0;
        _mm256_storeu_ps(dst, acc[r][0]);
        _mm256_storeu_ps(dst + kV, acc[r][1]);
      }
    }
  }
}

template <int MI, int KB>
__attribute__((target("avx2,fma"))) void weight_grad_tile(const float* grad,
                                                          const float* const* rows,
                                                          const Geometry& g, float* sums,
                                                          size_t sums_row) {
  __m256 acc[MI][KB];
  LOL_TRAINER_UNROLL
  for (int i = 0; i < MI; ++i) {
    LOL_TRAINER_UNROLL
    for (int j = 0; j < KB; ++j)
      acc[i][j] = _mm256_setzero_ps();
  }
  for (int y = 0; y < g.h; ++y) {
    const float* gy = grad + static_cast<size_t>(y) * g.w;
    const size_t py = static_cast<size_t>(y) * g.wp;
    for (int x = 0; x < g.w; x += kV) {
      __m256 gv[MI];
      LOL_TRAINER_UNROLL
      for (int i = 0; i < MI; ++i)
        gv[i] = _mm256_loadu_ps(gy + i * g.n + x);
      LOL_TRAINER_UNROLL
      for (int j = 0; j < KB; ++j) {
        const __m256 b = _mm256_loadu_ps(rows[j] + py + x);
        LOL_TRAINER_UNROLL
        for (int i = 0; i < MI; ++i)
          acc[i][j] = _mm256_fmadd_ps(gv[i], b, acc[i][j]);
      }
    }
  }
  LOL_TRAINER_UNROLL
  for (int i = 0; i < MI; ++i) {
    LOL_TRAINER_UNROLL
    for (int j = 0; j < KB; ++j) {
      float* s = sums + i * sums_row + j * kV;
      _mm256_storeu_ps(s, _mm256_add_ps(_mm256_loadu_ps(s), acc[i][j]));
    }
  }
}

}  // namespace avx2

// The drivers, the same for both instruction sets: Isa is avx512 or avx2 (as a tag type).
struct Avx512Tag {};
struct Avx2Tag {};

template <int R>
void conv_rows(Avx512Tag, const float* a, const float* bias, int cin, const float* xpad,
               const Geometry& g, float* out) {
  avx512::conv_rows<R>(a, bias, cin, xpad, g, out);
}
template <int R>
void conv_rows(Avx2Tag, const float* a, const float* bias, int cin, const float* xpad,
               const Geometry& g, float* out) {
  avx2::conv_rows<R>(a, bias, cin, xpad, g, out);
}
template <int MI, int KB>
void weight_grad_tile(Avx512Tag, const float* grad, const float* const* rows, const Geometry& g,
                      float* sums, size_t sums_row) {
  avx512::weight_grad_tile<MI, KB>(grad, rows, g, sums, sums_row);
}
template <int MI, int KB>
void weight_grad_tile(Avx2Tag, const float* grad, const float* const* rows, const Geometry& g,
                      float* sums, size_t sums_row) {
  avx2::weight_grad_tile<MI, KB>(grad, rows, g, sums, sums_row);
}

template <class Isa, int R>
void conv_rows_up_to(Isa isa, int r, const float* a, const float* bias, int cin, const float* xpad,
                     const Geometry& g, float* out) {
  if constexpr (R > 1) {
    if (r < R) return conv_rows_up_to<Isa, R - 1>(isa, r, a, bias, cin, xpad, g, out);
  }
  conv_rows<R>(isa, a, bias, cin, xpad, g, out);
}

template <class Isa, int MI, int KB>
void weight_grad_tile_up_to(Isa isa, int mi, int kb, const float* grad, const float* const* rows,
                            const Geometry& g, float* sums, size_t sums_row) {
  if constexpr (MI > 1) {
    if (mi < MI) {
      return weight_grad_tile_up_to<Isa, MI - 1, KB>(isa, mi, kb, grad, rows, g, sums, sums_row);
    }
  }
  if constexpr (KB > 1) {
    if (kb < KB) {
      return weight_grad_tile_up_to<Isa, MI, KB - 1>(isa, mi, kb, grad, rows, g, sums, sums_row);
    }
  }
  weight_grad_tile<MI, KB>(isa, grad, rows, g, sums, sums_row);
}

template <class Isa, int kMr>
void simd_conv(Isa isa, const float* packed, const float* bias, int m, int cin, const float* xpad,
               const Geometry& g, float* out) {
  const size_t k = static_cast<size_t>(cin) * 9;
  for (int i0 = 0; i0 < m; i0 += kMr) {
    conv_rows_up_to<Isa, kMr>(isa, std::min(kMr, m - i0), packed + i0 * k,
                              bias ? bias + i0 : nullptr, cin, xpad, g, out + i0 * g.n);
  }
}

template <class Isa, int kV, int kMi, int kKb>
void simd_weight_grad(Isa isa, int m, int cin, const float* grad, const float* xpad,
                      const Geometry& g, float* sums) {
  const int k = cin * 9;
  const size_t sums_row = static_cast<size_t>(k) * kV;
  for (int i0 = 0; i0 < m; i0 += kMi) {
    const int mi = std::min(kMi, m - i0);
    for (int k0 = 0; k0 < k; k0 += kKb) {
      const int kb = std::min(kKb, k - k0);
      const float* rows[kKb];
      for (int j = 0; j < kb; ++j) {
        const int ci = (k0 + j) / 9, tap = (k0 + j) % 9;
        rows[j] = xpad + ci * g.padded + (tap / 3) * g.wp + tap % 3;
      }
      weight_grad_tile_up_to<Isa, kMi, kKb>(isa, mi, kb, grad + i0 * g.n, rows, g,
                                            sums + i0 * sums_row + static_cast<size_t>(k0) * kV,
                                            sums_row);
    }
  }
}
#endif  // x86

int vector_width(int kernel) {
  return kernel == kAvx512 ? 16 : kernel == kAvx2 ? 8 : 1;
}
int row_block(int kernel) {
  return kernel == kAvx512 ? 8 : 6;
}

int choose_kernel(const NetworkConfig& c) {
#ifdef LOL_TRAINER_X86
  const std::string target = lol::simd_target();
  const bool avx512 = target == "avx512", avx2 = avx512 || target == "avx2";
  if (avx512 && c.width % 32 == 0) return kAvx512;
  if (avx2 && c.width % 16 == 0 && __builtin_cpu_supports("fma")) return kAvx2;
#else
  (void)c;
#endif
  return kEigen;
}

}  // namespace

Network::Network(const NetworkConfig& config, uint32_t seed) : config_(config) {
  const NetworkConfig& c = config_;
  if (c.in_channels <= 0 || c.cond_dim < 0 || c.hidden <= 0 || c.hidden_layers < 0 ||
      c.out_channels <= 0 || c.height <= 0 || c.width <= 0) {
    throw std::invalid_argument("lol_trainer::Network: invalid NetworkConfig");
  }
  size_t offset = 0;
  for (int l = 0; l <= c.hidden_layers; ++l) {
    const bool output = l == c.hidden_layers;
    Layer layer;
    layer.cin = l == 0 ? c.in_channels : c.hidden;
    layer.cout = output ? c.out_channels : c.hidden;
    layer.weight = offset;
    offset += static_cast<size_t>(layer.cout) * layer.cin * 9;
    layer.bias = offset;
    offset += layer.cout;
    if (!output) {
      layer.cond_weight = offset;
      offset += static_cast<size_t>(layer.cout) * c.cond_dim;
      layer.cond_bias = offset;
      offset += layer.cout;
    }
    layers_.push_back(layer);
  }
  params_.assign(offset, 0.0f);
  grads_.assign(offset, 0.0f);

  std::mt19937 rng(seed);
  for (const Layer& layer : layers_) {
    const bool output = &layer == &layers_.back();
    const size_t fan_in = static_cast<size_t>(layer.cin) * 9;
    const float bound = std::sqrt(6.0f / static_cast<float>(fan_in)) * (output ? 0.1f : 1.0f);
    fill_uniform(params_.data() + layer.weight, fan_in * layer.cout, bound, rng);
    if (!output) {
      fill_uniform(params_.data() + layer.cond_weight, static_cast<size_t>(layer.cout) * c.cond_dim,
                   0.01f, rng);
    }
  }
  kernel_ = choose_kernel(c);
}

void Network::zero_grad() {
  std::fill(grads_.begin(), grads_.end(), 0.0f);
}

void Network::resize_buffers(int batch) {
  if (batch == batch_ && !cache_.empty()) return;
  const NetworkConfig& c = config_;
  const Geometry g = geometry(c);
  const size_t b = static_cast<size_t>(batch);
  cache_.resize(b * (c.in_channels * g.n + c.cond_dim + 2 * c.hidden_layers * c.hidden * g.n));
  grad_z_.resize(b * c.hidden * g.n);
  grad_x_.resize(b * c.hidden * g.n);
  const size_t max_channels =
      static_cast<size_t>(std::max(std::max(c.in_channels, c.hidden), c.out_channels));
  size_t max_weights = 0;
  for (const Layer& layer : layers_) {
    max_weights = std::max(max_weights, static_cast<size_t>(layer.cout) * layer.cin * 9);
  }
  if (kernel_ == kEigen) {
    col_.resize(max_channels * 9 * g.n);
    grad_col_.resize(max_channels * 9 * g.n);
  } else {
    padded_.resize(max_channels * g.padded, 0.0f);  // the border stays zero
    packed_.resize(params_.size());
    packed_transposed_.resize(max_weights);
    weight_grad_sums_.resize(max_weights * vector_width(kernel_));
  }
  channel_.resize(max_channels);
  batch_ = batch;
}

void Network::conv(const float* weight, const float* packed, const float* bias, int m, int cin,
                   const float* x, float* out) {
  const Geometry g = geometry(config_);
  const Eigen::Index n = static_cast<Eigen::Index>(g.n), k = static_cast<Eigen::Index>(cin) * 9;
#ifdef LOL_TRAINER_X86
  if (kernel_ != kEigen) {
    pad(x, cin, g, padded_.data());
    if (kernel_ == kAvx512) {
      simd_conv<Avx512Tag, avx512::kMr>(Avx512Tag{}, packed, bias, m, cin, padded_.data(), g, out);
    } else {
      simd_conv<Avx2Tag, avx2::kMr>(Avx2Tag{}, packed, bias, m, cin, padded_.data(), g, out);
    }
    return;
  }
#endif
  (void)packed;
  im2col(x, cin, g.h, g.w, col_.data());
  MatrixMap o(out, m, n);
  o.noalias() = ConstMatrixMap(weight, m, k) * ConstMatrixMap(col_.data(), k, n);
  if (bias) o.colwise() += ConstVectorMap(bias, m);
}

void Network::conv_input_grad(const float* weight, const float* packed, int m, int cin,
                              const float* grad_out, float* grad_x) {
  const Geometry g = geometry(config_);
  const Eigen::Index n = static_cast<Eigen::Index>(g.n), k = static_cast<Eigen::Index>(cin) * 9;
#ifdef LOL_TRAINER_X86
  if (kernel_ != kEigen) {
    // The input gradient is the convolution of grad_out with the transposed, flipped kernel
    // (packed by backward()): grad_x[ci] = sum_{co,tap} w[co][ci][8-tap] grad_out[co](shifted).
    pad(grad_out, m, g, padded_.data());
    if (kernel_ == kAvx512) {
      simd_conv<Avx512Tag, avx512::kMr>(Avx512Tag{}, packed, nullptr, cin, m, padded_.data(), g,
                                        grad_x);
    } else {
      simd_conv<Avx2Tag, avx2::kMr>(Avx2Tag{}, packed, nullptr, cin, m, padded_.data(), g, grad_x);
    }
    return;
  }
#endif
  (void)packed;
  MatrixMap(grad_col_.data(), k, n).noalias() =
      ConstMatrixMap(weight, m, k).transpose() * ConstMatrixMap(grad_out, m, n);
  std::fill(grad_x, grad_x + cin * g.n, 0.0f);
  col2im_add(grad_col_.data(), cin, g.h, g.w, grad_x);
}

void Network::conv_weight_grad_begin(int m, int cin) {
  if (kernel_ == kEigen) return;
  std::fill_n(weight_grad_sums_.begin(), static_cast<size_t>(m) * cin * 9 * vector_width(kernel_),
              0.0f);
}

void Network::conv_weight_grad_add(int m, int cin, const float* grad_out, const float* x,
                                   float* grad_weight) {
  const Geometry g = geometry(config_);
  const Eigen::Index n = static_cast<Eigen::Index>(g.n), k = static_cast<Eigen::Index>(cin) * 9;
#ifdef LOL_TRAINER_X86
  if (kernel_ != kEigen) {
    pad(x, cin, g, padded_.data());
    if (kernel_ == kAvx512) {
      simd_weight_grad<Avx512Tag, avx512::kV, avx512::kMi, avx512::kKb>(
          Avx512Tag{}, m, cin, grad_out, padded_.data(), g, weight_grad_sums_.data());
    } else {
      simd_weight_grad<Avx2Tag, avx2::kV, avx2::kMi, avx2::kKb>(
          Avx2Tag{}, m, cin, grad_out, padded_.data(), g, weight_grad_sums_.data());
    }
    return;
  }
#endif
  im2col(x, cin, g.h, g.w, col_.data());
  MatrixMap(grad_weight, m, k).noalias() +=
      ConstMatrixMap(grad_out, m, n) * ConstMatrixMap(col_.data(), k, n).transpose();
}

void Network::conv_weight_grad_end(int m, int cin, float* grad_weight) {
  if (kernel_ == kEigen) return;
  const int v = vector_width(kernel_);
  const size_t count = static_cast<size_t>(m) * cin * 9;
  for (size_t i = 0; i < count; ++i) {
    const float* lanes = weight_grad_sums_.data() + i * v;
    float sum = 0.0f;
    for (int lane = 0; lane < v; ++lane)
      sum += lanes[lane];
    grad_weight[i] += sum;
  }
}

void Network::forward(const float* input, const float* cond, int batch, float* output) {
  if (batch < 0) throw std::invalid_argument("lol_trainer::Network::forward: batch < 0");
  resize_buffers(batch);
  const NetworkConfig& c = config_;
  const Geometry g = geometry(c);
  const Eigen::Index n = static_cast<Eigen::Index>(g.n);
  const size_t plane = c.hidden * g.n;
  float* in_copy = cache_.data();
  float* cond_copy = in_copy + batch * c.in_channels * g.n;
  float* acts = cond_copy + static_cast<size_t>(batch) * c.cond_dim;  // act_l, then sig_l
  if (batch == 0) return;
  std::memcpy(in_copy, input, sizeof(float) * batch * c.in_channels * g.n);
  if (c.cond_dim > 0) std::memcpy(cond_copy, cond, sizeof(float) * batch * c.cond_dim);
  // The SIMD path's packed weights sit at the same offsets as in params_.
  const auto packed = [&](const Layer& L) {
    return kernel_ == kEigen ? nullptr : packed_.data() + L.weight;
  };
  if (kernel_ != kEigen) {
    for (const Layer& L : layers_) {
      const float* w = params_.data() + L.weight;
      const int k = L.cin * 9;
      pack(L.cout, k, row_block(kernel_), packed_.data() + L.weight,
           [&](int i, int j) { return w[static_cast<size_t>(i) * k + j]; });
    }
  }

  for (int b = 0; b < batch; ++b) {
    const float* x = in_copy + b * c.in_channels * g.n;
    const ConstVectorMap cond_b(cond_copy + static_cast<size_t>(b) * c.cond_dim, c.cond_dim);
    for (int l = 0; l < c.hidden_layers; ++l) {
      const Layer& L = layers_[l];
      VectorMap channel_bias(channel_.data(), L.cout);
      channel_bias = ConstVectorMap(params_.data() + L.bias, L.cout) +
                     ConstVectorMap(params_.data() + L.cond_bias, L.cout);
      channel_bias.noalias() +=
          ConstMatrixMap(params_.data() + L.cond_weight, L.cout, c.cond_dim) * cond_b;
      float* act = acts + (2 * static_cast<size_t>(l) * batch + b) * plane;
      float* sig = acts + ((2 * static_cast<size_t>(l) + 1) * batch + b) * plane;
      conv(params_.data() + L.weight, packed(L), channel_.data(), L.cout, L.cin, x, act);
      ArrayMap za(act, L.cout * n), sa(sig, L.cout * n);
      sa = (1.0f + (-za).exp()).inverse();
      za *= sa;
      x = act;
    }
    const Layer& L = layers_.back();
    conv(params_.data() + L.weight, packed(L), params_.data() + L.bias, L.cout, L.cin, x,
         output + b * L.cout * g.n);
  }
}

void Network::backward(const float* grad_output, float* grad_input) {
  const NetworkConfig& c = config_;
  const int batch = batch_;
  if (batch == 0) return;
  const Geometry g = geometry(c);
  const Eigen::Index n = static_cast<Eigen::Index>(g.n);
  const size_t plane = c.hidden * g.n;
  const float* in_copy = cache_.data();
  const float* cond_copy = in_copy + batch * c.in_channels * g.n;
  const float* acts = cond_copy + static_cast<size_t>(batch) * c.cond_dim;
  const auto act_of = [&](int l) { return acts + 2 * static_cast<size_t>(l) * batch * plane; };
  const auto sig_of = [&](int l) {
    return acts + (2 * static_cast<size_t>(l) + 1) * batch * plane;
  };

  // Layer by layer, every sample: grad_top is dLoss/d(the layer's output), (B, cout, H, W).
  const float* grad_top = grad_output;
  for (int l = c.hidden_layers; l >= 0; --l) {
    const Layer& L = layers_[l];
    const bool hidden = l < c.hidden_layers;
    const size_t out_plane = L.cout * g.n, in_plane = L.cin * g.n;
    const float* grad = grad_top;  // dLoss/d(pre-activation)
    if (hidden) {
      // Through SiLU: d/dz z s(z) = s + z s (1 - s) = s + act (1 - s).
      const Eigen::Index count = static_cast<Eigen::Index>(batch * out_plane);
      const ConstArrayMap act(act_of(l), count), sig(sig_of(l), count);
      ArrayMap(grad_z_.data(), count) = ConstArrayMap(grad_top, count) * (sig + act * (1.0f - sig));
      grad = grad_z_.data();
    }
    VectorMap bias_grad(channel_.data(), L.cout);
    for (int b = 0; b < batch; ++b) {
      bias_grad.noalias() = ConstMatrixMap(grad + b * out_plane, L.cout, n).rowwise().sum();
      VectorMap(grads_.data() + L.bias, L.cout) += bias_grad;
      if (hidden) {
        VectorMap(grads_.data() + L.cond_bias, L.cout) += bias_grad;
        MatrixMap(grads_.data() + L.cond_weight, L.cout, c.cond_dim).noalias() +=
            bias_grad *
            ConstVectorMap(cond_copy + static_cast<size_t>(b) * c.cond_dim, c.cond_dim).transpose();
      }
    }
    float* grad_weight = grads_.data() + L.weight;
    conv_weight_grad_begin(L.cout, L.cin);
    for (int b = 0; b < batch; ++b) {
      const float* x = l == 0 ? in_copy + b * in_plane : act_of(l - 1) + b * in_plane;
      conv_weight_grad_add(L.cout, L.cin, grad + b * out_plane, x, grad_weight);
    }
    conv_weight_grad_end(L.cout, L.cin, grad_weight);

    if (l == 0 && grad_input == nullptr) break;
    float* grad_x = l == 0 ? grad_input : grad_x_.data();
    const float* w = params_.data() + L.weight;
    if (kernel_ != kEigen) {
      // The transposed, flipped kernel: row ci, column co*9 + tap is w[co][ci][8 - tap].
      const int cin9 = L.cin * 9;
      pack(L.cin, L.cout * 9, row_block(kernel_), packed_transposed_.data(), [&](int i, int j) {
        return w[static_cast<size_t>(j / 9) * cin9 + i * 9 + (8 - j % 9)];
      });
    }
    for (int b = 0; b < batch; ++b) {
      conv_input_grad(w, packed_transposed_.data(), L.cout, L.cin, grad + b * out_plane,
                      grad_x + b * in_plane);
    }
    grad_top = grad_x;
  }
}

float clip_grad_norm(std::vector<float>& grads, float max_norm) {
  double sum = 0.0;
  for (const float g : grads)
    sum += static_cast<double>(g) * g;
  const double norm = std::sqrt(sum);
  if (norm > max_norm) {
    const float scale = static_cast<float>(max_norm / norm);
    for (float& g : grads)
      g *= scale;
  }
  return static_cast<float>(norm);
}

AdamW::AdamW(size_t parameters, float lr, float weight_decay, float beta1, float beta2, float eps)
    : lr_(lr),
      weight_decay_(weight_decay),
      beta1_(beta1),
      beta2_(beta2),
      eps_(eps),
      m_(parameters, 0.0f),
      v_(parameters, 0.0f) {}

void AdamW::step(std::vector<float>& params, const std::vector<float>& grads) {
  if (params.size() != m_.size() || grads.size() != m_.size()) {
    throw std::invalid_argument("lol_trainer::AdamW::step: size mismatch");
  }
  ++t_;
  const double t = static_cast<double>(t_);
  const float correction1 = static_cast<float>(1.0 - std::pow(static_cast<double>(beta1_), t));
  const float correction2 = static_cast<float>(1.0 - std::pow(static_cast<double>(beta2_), t));
  const float decay = 1.0f - lr_ * weight_decay_;
  for (size_t i = 0; i < params.size(); ++i) {
    const float g = grads[i];
    const float m = beta1_ * m_[i] + (1.0f - beta1_) * g;
    const float v = beta2_ * v_[i] + (1.0f - beta2_) * g * g;
    m_[i] = m;
    v_[i] = v;
    const float m_hat = m / correction1, v_hat = v / correction2;
    params[i] = params[i] * decay - lr_ * m_hat / (std::sqrt(v_hat) + eps_);
  }
}

}  // namespace lol_trainer
