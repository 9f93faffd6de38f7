// A plain, slow, double-precision reference of DESIGN.md's operators and loss, written straight
// from the formulas (3x3 stencils over clamped indices, brute-force window maxima), independent of
// the library's separable kernels. Tests compare the library against it on every SIMD target.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace ref {

struct Params {
  double lo = -1.0, hi = 1.0;
  bool central = false;
  double threshold = 0.05;
  double kappa = 1.0;
  double sigma_gate = 1.0;
  double lambda = 0.01;
  bool mean = true;
};

struct Dims {
  int64_t b, c, h, w;
  int64_t plane() const { return h * w; }
  int64_t size() const { return b * c * h * w; }
};

inline int64_t clamp_index(int64_t i, int64_t n) {
  return std::min(std::max(i, int64_t{0}), n - 1);
}

// Stencil weights kx[di + 1][dj + 1]; ky is its transpose.
inline double stencil_x(bool central, int di, int dj) {
  static const double sobel[3][3] = {{-1, 0, 1}, {-2, 0, 2}, {-1, 0, 1}};
  static const double diff[3][3] = {{0, 0, 0}, {-0.5, 0, 0.5}, {0, 0, 0}};
  return central ? diff[di + 1][dj + 1] : sobel[di + 1][dj + 1];
}
inline double stencil_y(bool central, int di, int dj) {
  return stencil_x(central, dj, di);
}

// Per-pixel state of E on one plane: gx, gy, u, E.
struct EdgePlane {
  std::vector<double> gx, gy, u, e;
};

inline EdgePlane edges_plane(const Params& p, const double* x, int64_t h, int64_t w) {
  EdgePlane out;
  const int64_t n = h * w;
  out.gx.assign(n, 0.0);
  out.gy.assign(n, 0.0);
  out.u.assign(n, 0.0);
  out.e.assign(n, 0.0);
  const double full = p.central ? (p.hi - p.lo) / 2.0 : 4.0 * (p.hi - p.lo);
  for (int64_t i = 0; i < h; ++i) {
    for (int64_t j = 0; j < w; ++j) {
      double gx = 0.0, gy = 0.0;
      for (int di = -1; di <= 1; ++di) {
        for (int dj = -1; dj <= 1; ++dj) {
          const double v = x[clamp_index(i + di, h) * w + clamp_index(j + dj, w)];
          gx += stencil_x(p.central, di, dj) * v;
          gy += stencil_y(p.central, di, dj) * v;
        }
      }
      const int64_t k = i * w + j;
      out.gx[k] = gx;
      out.gy[k] = gy;
      out.u[k] = std::sqrt(gx * gx + gy * gy) / full;
      out.e[k] = std::min(std::max((out.u[k] - p.threshold) / (1.0 - p.threshold), 0.0), 1.0);
    }
  }
  return out;
}

// grad_x += (dE/dx)^T g on one plane, from the stencils directly.
inline void edges_backward_plane(const Params& p, const EdgePlane& ep, const double* g, int64_t h,
                                 int64_t w, double* grad_x) {
  const double full = p.central ? (p.hi - p.lo) / 2.0 : 4.0 * (p.hi - p.lo);
  for (int64_t i = 0; i < h; ++i) {
    for (int64_t j = 0; j < w; ++j) {
      const int64_t k = i * w + j;
      const double u = ep.u[k];
      if (!(u > p.threshold && u < 1.0)) continue;
      const double norm = u * full;
      const double de_dn = 1.0 / ((1.0 - p.threshold) * full);
      const double a = g[k] * de_dn * ep.gx[k] / norm, b = g[k] * de_dn * ep.gy[k] / norm;
      for (int di = -1; di <= 1; ++di) {
        for (int dj = -1; dj <= 1; ++dj) {
          grad_x[clamp_index(i + di, h) * w + clamp_index(j + dj, w)] +=
              a * stencil_x(p.central, di, dj) + b * stencil_y(p.central, di, dj);
        }
      }
    }
  }
}

// Brute-force dilation; arg[k] is the first maximum of the window in row-major order.
inline void dilate_plane(const double* a, int64_t h, int64_t w, int64_t r, double* out,
                         int64_t* arg) {
  for (int64_t i = 0; i < h; ++i) {
    for (int64_t j = 0; j < w; ++j) {
      int64_t best = -1;
      for (int64_t ii = std::max(i - r, int64_t{0}); ii <= std::min(i + r, h - 1); ++ii) {
        for (int64_t jj = std::max(j - r, int64_t{0}); jj <= std::min(j + r, w - 1); ++jj) {
          if (best < 0 || a[ii * w + jj] > a[best]) best = ii * w + jj;
        }
      }
      out[i * w + j] = a[best];
      if (arg) arg[i * w + j] = best;
    }
  }
}

// What decides which smooth piece the loss is on: E's regime per pixel of pred (dead zone, ramp,
// saturated), the dilation's arg-max and whether the cone saturates. Equal signatures at x - h and
// x + h mean central differences see no kink.
using Signature = std::vector<int64_t>;

struct LossResult {
  double loss = 0.0;
  std::vector<double> emerge, vanish, grad;
  Signature signature;
  // The smallest distance of any pixel to a kink: |u - t|, |u - 1| (pred and prev, ramp pixels),
  // |D / kappa - 1|, and the gap between a window's maximum and its nearest distinct value.
  double margin = INFINITY;
};

// The loss over NCHW tensors (DESIGN.md, "The loss"), with its analytic gradient.
inline LossResult loss(const Params& p, const Dims& d, const std::vector<double>& pred,
                       const std::vector<double>& prev, const std::vector<double>* mask,
                       const std::vector<int64_t>& radius, const std::vector<double>* sigma,
                       bool with_margin = false) {
  LossResult res;
  const int64_t n = d.plane();
  const double norm = p.mean ? 1.0 / static_cast<double>(d.c * n) : 1.0;
  res.emerge.assign(d.b, 0.0);
  res.vanish.assign(d.b, 0.0);
  res.grad.assign(d.size(), 0.0);
  auto presence = [&](double v) { return std::min(1.0, v / p.kappa); };
  auto note = [&](double distance) { res.margin = std::min(res.margin, std::fabs(distance)); };
  for (int64_t b = 0; b < d.b; ++b) {
    const double w_b = sigma ? std::max(0.0, 1.0 - (*sigma)[b] / p.sigma_gate) : 1.0;
    const double scale = p.lambda / static_cast<double>(d.b) * w_b * norm;
    for (int64_t c = 0; c < d.c; ++c) {
      const int64_t off = (b * d.c + c) * n;
      const EdgePlane eq = edges_plane(p, prev.data() + off, d.h, d.w);
      const EdgePlane ep = edges_plane(p, pred.data() + off, d.h, d.w);
      std::vector<double> dq(n), dp(n);
      std::vector<int64_t> arg(n);
      dilate_plane(eq.e.data(), d.h, d.w, radius[b], dq.data(), nullptr);
      dilate_plane(ep.e.data(), d.h, d.w, radius[b], dp.data(), arg.data());
      std::vector<double> g(n, 0.0);
      for (int64_t k = 0; k < n; ++k) {
        const double m = mask ? (*mask)[k] : 1.0;
        res.emerge[b] += ep.e[k] * m * (1.0 - presence(dq[k]));
        res.vanish[b] += eq.e[k] * m * (1.0 - presence(dp[k]));
        g[k] += m * (1.0 - presence(dq[k]));
        if (dp[k] / p.kappa < 1.0) g[arg[k]] += -eq.e[k] * m / p.kappa;
        const double u = ep.u[k];
        res.signature.push_back(u <= p.threshold ? 0 : (u < 1.0 ? 1 : 2));
        res.signature.push_back(arg[k]);
        res.signature.push_back(dp[k] / p.kappa < 1.0);
      }
      for (int64_t k = 0; k < n; ++k)
        g[k] *= scale;
      edges_backward_plane(p, ep, g.data(), d.h, d.w, res.grad.data() + off);
      if (!with_margin) continue;
      for (const EdgePlane* e : {&eq, &ep}) {
        for (int64_t k = 0; k < n; ++k) {
          if (e->u[k] > 0.0) {
            note(e->u[k] - p.threshold);
            note(e->u[k] - 1.0);
          }
        }
      }
      for (int64_t k = 0; k < n; ++k) {
        if (dq[k] > 0.0) note(dq[k] / p.kappa - 1.0);
        if (dp[k] > 0.0) note(dp[k] / p.kappa - 1.0);
      }
      // Near-ties in the pred dilation's windows.
      const int64_t r = radius[b];
      for (int64_t i = 0; i < d.h; ++i) {
        for (int64_t j = 0; j < d.w; ++j) {
          const double top = dp[i * d.w + j];
          for (int64_t ii = std::max(i - r, int64_t{0}); ii <= std::min(i + r, d.h - 1); ++ii) {
            for (int64_t jj = std::max(j - r, int64_t{0}); jj <= std::min(j + r, d.w - 1); ++jj) {
              const double v = ep.e[ii * d.w + jj];
              if (v != top) note(top - v);
            }
          }
        }
      }
    }
    res.emerge[b] *= norm;
    res.vanish[b] *= norm;
    res.loss += w_b * (res.emerge[b] + res.vanish[b]);
  }
  res.loss *= p.lambda / static_cast<double>(d.b);
  return res;
}

// Frames of piecewise-constant rectangles ("sprites") on a background, in NCHW. Each sprite
// has a random per-channel value in [-0.8, 0.8]; `shift` moves every sprite by (dy, dx).
struct Sprite {
  int64_t top, left, height, width;
  std::vector<double> value;  // per channel
};

inline std::vector<Sprite> random_sprites(std::mt19937& rng, int64_t count, int64_t c, int64_t h,
                                          int64_t w) {
  std::uniform_int_distribution<int64_t> row(0, h - 1), col(0, w - 1);
  std::uniform_int_distribution<int64_t> size_h(2, std::max<int64_t>(2, h / 3));
  std::uniform_int_distribution<int64_t> size_w(2, std::max<int64_t>(2, w / 3));
  std::uniform_real_distribution<double> value(-0.8, 0.8);
  std::vector<Sprite> sprites;
  for (int64_t s = 0; s < count; ++s) {
    Sprite sp{row(rng), col(rng), size_h(rng), size_w(rng), {}};
    for (int64_t k = 0; k < c; ++k)
      sp.value.push_back(value(rng));
    sprites.push_back(sp);
  }
  return sprites;
}

// Draws one (C, H, W) frame into out (NCHW sample), background `background`, plus N(0, noise).
inline void draw_sprites(const std::vector<Sprite>& sprites, int64_t c, int64_t h, int64_t w,
                         int64_t dy, int64_t dx, double background, double noise, std::mt19937& rng,
                         double* out) {
  std::normal_distribution<double> jitter(0.0, noise);
  for (int64_t k = 0; k < c * h * w; ++k)
    out[k] = background;
  for (const Sprite& s : sprites) {
    for (int64_t ch = 0; ch < c; ++ch) {
      for (int64_t i = s.top + dy; i < s.top + dy + s.height; ++i) {
        for (int64_t j = s.left + dx; j < s.left + dx + s.width; ++j) {
          if (i >= 0 && i < h && j >= 0 && j < w) out[(ch * h + i) * w + j] = s.value[ch];
        }
      }
    }
  }
  if (noise > 0.0) {
    for (int64_t k = 0; k < c * h * w; ++k)
      out[k] += jitter(rng);
  }
}

inline std::vector<float> to_float(const std::vector<double>& v) {
  return std::vector<float>(v.begin(), v.end());
}
inline std::vector<double> to_double(const std::vector<float>& v) {
  return std::vector<double>(v.begin(), v.end());
}

// NCHW <-> NHWC for (B, C, H, W).
template <class T>
std::vector<T> nchw_to_nhwc(const std::vector<T>& x, const Dims& d) {
  std::vector<T> y(x.size());
  for (int64_t b = 0; b < d.b; ++b)
    for (int64_t c = 0; c < d.c; ++c)
      for (int64_t k = 0; k < d.plane(); ++k)
        y[(b * d.plane() + k) * d.c + c] = x[(b * d.c + c) * d.plane() + k];
  return y;
}
template <class T>
std::vector<T> nhwc_to_nchw(const std::vector<T>& y, const Dims& d) {
  std::vector<T> x(y.size());
  for (int64_t b = 0; b < d.b; ++b)
    for (int64_t c = 0; c < d.c; ++c)
      for (int64_t k = 0; k < d.plane(); ++k)
        x[(b * d.c + c) * d.plane() + k] = y[(b * d.plane() + k) * d.c + c];
  return x;
}

}  // namespace ref
