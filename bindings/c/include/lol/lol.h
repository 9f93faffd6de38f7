/*
 * lol — the Lieb-Robinson locality loss for diffusion world models. C ABI.
 *
 * This header is the whole C interface. It is valid C99 and C++; every function is
 * extern "C", never throws, never prints, and returns an int status (LOL_OK = 0).
 * On failure lol_last_error() holds a message naming the argument and its value, and
 * no output buffer has been written.
 *
 * Tensors are float32, contiguous, shape (B, C, H, W) = (batch, channels, height, width):
 *   layout LOL_LAYOUT_NCHW: element (b, c, i, j) is at ((b*C + c)*H + i)*W + j
 *   layout LOL_LAYOUT_NHWC: element (b, c, i, j) is at ((b*H + i)*W + j)*C + c
 * The static mask is (H, W), row-major: M[i*W + j], values in [0, 1], shared by every sample
 * and channel. Per-sample arrays (radius, sigma, emerge, vanish) have B entries.
 *
 * Output buffers must not overlap the inputs or each other (checked: LOL_ERR_INVALID_ARGUMENT).
 * A call keeps no pointer after it returns.
 *
 * Threads (tests/test_concurrency.cpp checks this under ThreadSanitizer):
 * - Every function may be called from any number of threads at once, as long as no buffer that
 *   one call writes is read or written by another call running at the same time. Inputs (and the
 *   mask, radius and sigma arrays) may be shared by any number of concurrent calls. Results are
 *   the same bits as when the calls run one after another, whatever the thread counts.
 * - Handles (lol_radius_histogram, lol_mask_estimator) are read by quantile, total, save,
 *   finalize and the `from` of merge: any number of these may run at once on one handle. add,
 *   the `into` of merge, and destroy change the handle: while one of them runs, no other call
 *   may use that handle. lol does no locking of its own on a handle.
 * - lol_last_error() is per thread: it describes the last failed call of the calling thread.
 * - lol's worker threads come from one process-wide pool (and per-thread workspace memory from
 *   one pool); concurrent calls that find the pool busy start threads of their own, so two calls
 *   with num_threads = 0 each use every core.
 *
 * Sizes: a tensor of more than 2^56 bytes (more than any x86-64 process can address) is
 * refused with LOL_ERR_SHAPE before anything is read or allocated. When memory runs out, a call
 * returns LOL_ERR_OUT_OF_MEMORY, has written no output, changed no handle and leaked nothing.
 */
#ifndef LOL_LOL_H
#define LOL_LOL_H

#include <stddef.h>
#include <stdint.h>

#include "lol/export.h"
#include "lol/version.h" /* LOL_VERSION_MAJOR/MINOR/PATCH: compare with lol_version_string() */

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes. The values are pinned and never change meaning. */
#define LOL_OK 0
#define LOL_ERR_INVALID_ARGUMENT 1 /* a null pointer, an option or a value out of its range */
#define LOL_ERR_SHAPE 2            /* a size that is not positive, or a tensor over 2^56 bytes */
#define LOL_ERR_NONFINITE 3        /* NaN or Inf in an input while check_finite = 1 */
#define LOL_ERR_OUT_OF_MEMORY 4    /* memory could not be allocated (nothing was written) */
#define LOL_ERR_INTERNAL 5         /* a bug in lol: please report it with the message */

#define LOL_LAYOUT_NCHW 0
#define LOL_LAYOUT_NHWC 1

#define LOL_GRADIENT_SOBEL 0
#define LOL_GRADIENT_CENTRAL 1

#define LOL_REDUCTION_MEAN 0
#define LOL_REDUCTION_SUM 1

/* A short English name of a status ("ok", "invalid argument", ...); "unknown status" otherwise. */
LOL_API const char* lol_status_string(int status);

/* The message of this thread's last failed call ("" if none failed yet); a successful call
 * leaves it as it is. Valid until the next failed lol call on this thread. */
LOL_API const char* lol_last_error(void);

/* "MAJOR.MINOR.PATCH" of the library that is linked. */
LOL_API const char* lol_version_string(void);

/* The instruction set chosen at run time: "scalar", "sse2", "avx2" or "avx512". The best the
 * CPU and OS support, or the one the environment variable LOL_SIMD=scalar|sse2|avx2|avx512
 * asks for, capped at what the CPU supports. Read once, on the first call into lol. */
LOL_API const char* lol_simd_target(void);

typedef struct lol_shape {
  int64_t batch, channels, height, width; /* each > 0 */
  int32_t layout;                         /* LOL_LAYOUT_NCHW or LOL_LAYOUT_NHWC */
} lol_shape;

typedef struct lol_options {
  uint32_t struct_size;     /* sizeof(lol_options); lets the struct grow without breaking callers */
  float value_lo, value_hi; /* the frames' value range: -1, 1; hi - lo in [1e-16, 1e16] */
  int32_t gradient_operator; /* LOL_GRADIENT_SOBEL = 0 (default), LOL_GRADIENT_CENTRAL = 1 */
  float edge_threshold;      /* dead zone t in [0, 1): 0.05 */
  float cone_sharpness;      /* kappa in (0, 1]: 1.0 (the paper's formula) */
  float sigma_gate;          /* > 0, finite: 1.0; w_b = max(0, 1 - sigma_b / sigma_gate) */
  float lambda;              /* >= 0, finite: 0.01 */
  int32_t reduction;         /* LOL_REDUCTION_MEAN = 0 (default), LOL_REDUCTION_SUM = 1 */
  int32_t num_threads;       /* >= 0; 0 = all cores it may run on (default), 1 = calling thread */
  int32_t check_finite; /* 1 = reject NaN/Inf inputs with LOL_ERR_NONFINITE (default), 0 = skip;
                           1 also rejects frame values beyond +-2^124 (LOL_ERR_INVALID_ARGUMENT),
                           whose edge responses overflow float */
} lol_options;

/* Fills *options with the defaults above. A NULL options pointer passed to any function below
 * means these defaults. */
LOL_API void lol_options_default(lol_options* options);

/* Boundary map E(x) in [0, 1]: edges has the shape and layout of x. */
LOL_API int lol_edges(const lol_options* options, const lol_shape* shape, const float* x,
                      float* edges);

/* Vector-Jacobian product of E: grad_x = (dE/dx)^T grad_edges; all three like x. */
LOL_API int lol_edges_backward(const lol_options* options, const lol_shape* shape, const float* x,
                               const float* grad_edges, float* grad_x);

/* Grey-scale dilation of every (H, W) plane of a with the square window of side 2*radius + 1,
 * clipped at the border; radius >= 0. out has the shape and layout of a. Uses all cores; a is
 * not checked for NaN/Inf. */
LOL_API int lol_dilate(const lol_shape* shape, const float* a, int32_t radius, float* out);

/* Vector-Jacobian product of the dilation: grad_a = (dDilate/da)^T grad_out, every window's
 * gradient routed to its arg-max, ties to the smallest (row, column). All like a. */
LOL_API int lol_dilate_backward(const lol_shape* shape, const float* a, int32_t radius,
                                const float* grad_out, float* grad_a);

/* The locality loss and its gradient, in one call:
 *   emerge_b = N * sum_p E(pred)[p] * M[p] * (1 - P(Dilate_r(E(prev)))[p])
 *   vanish_b = N * sum_p E(prev)[p] * M[p] * (1 - P(Dilate_r(E(pred)))[p])
 *   L = lambda / B * sum_b w_b * (emerge_b + vanish_b),  w_b = max(0, 1 - sigma_b / sigma_gate)
 * with r = radius[b], P(v) = min(1, v / kappa), N = 1/(C*H*W) (mean) or 1 (sum).
 * emerge and vanish, when given, receive the unweighted emerge_b and vanish_b (no lambda, w_b,
 * or 1/B). grad_pred, when given, receives dL/dpred (like pred); NULL computes the value alone. */
LOL_API int lol_loss(const lol_options* options, const lol_shape* shape, const float* pred,
                     const float* prev, const float* mask, /* H*W, or NULL for all ones */
                     const int32_t* radius,                /* batch entries, each >= 0 */
                     const float* sigma,                   /* batch entries >= 0, or NULL: w = 1 */
                     float* loss,                          /* out: L */
                     float* emerge,                        /* out: batch entries, or NULL */
                     float* vanish,                        /* out: batch entries, or NULL */
                     float* grad_pred);                    /* out: like pred, or NULL */

/* ---- Data-driven estimators: the light-cone radius and the static-source mask ---- */

typedef struct lol_radius_options {
  uint32_t struct_size; /* sizeof(lol_radius_options) */
  float quantile;       /* q in (0, 1]: 1.0 = the exact maximum; q < 1 takes the ceil(q n)-th
                           smallest of the n edge-pixel distances, ignoring the farthest */
  float mask_threshold; /* in [0, 1]: 0.5; only pixels with M >= this are constrained */
  int32_t symmetric;    /* 0 (default) or 1: also require the vanish-direction inclusion */
  int32_t max_radius;   /* the cap, >= 0; -1 (default) = max(H, W) */
} lol_radius_options;

LOL_API void lol_radius_options_default(lol_radius_options* options);

/* r_t per transition prev[b] -> next[b]: the smallest r with supp E(next) within
 * Dilate_r(supp E(prev)) on the pixels where M >= mask_threshold, per channel, maximised over
 * channels, exactly (one chessboard distance transform per plane). An empty supp E(prev) facing a
 * non-empty target gives the cap; an empty target gives 0. The edge options come from `options`
 * (NULL = defaults). mask: H*W, or NULL. radius: out, batch entries. */
LOL_API int lol_light_cone_radius(const lol_options* options,
                                  const lol_radius_options* radius_options, const lol_shape* shape,
                                  const float* prev, const float* next, const float* mask,
                                  int32_t* radius);

/* A mergeable histogram of radii, for the dataset radius (a quantile of r_t). */
typedef struct lol_radius_histogram lol_radius_histogram;
LOL_API int lol_radius_histogram_create(lol_radius_histogram** out);
LOL_API void lol_radius_histogram_destroy(lol_radius_histogram* histogram); /* NULL is fine */
LOL_API int lol_radius_histogram_add(lol_radius_histogram* histogram, const int32_t* radii,
                                     int64_t count); /* radii >= 0; count >= 0 */
LOL_API int lol_radius_histogram_merge(lol_radius_histogram* into,
                                       const lol_radius_histogram* from);
/* The smallest r with at least ceil(q * total) radii <= r (0 when empty); q in (0, 1]. q's float
   rounding is forgiven by under half a rank (0.3f of 10 is the 3rd; q = 1 is the largest). */
LOL_API int lol_radius_histogram_quantile(const lol_radius_histogram* histogram, float q,
                                          int32_t* radius);
LOL_API int lol_radius_histogram_total(const lol_radius_histogram* histogram, int64_t* total);

/* The static-mask accumulator: counts per pixel of edge events and violations. */
typedef struct lol_mask_estimator lol_mask_estimator;
typedef struct lol_mask_options {
  uint32_t struct_size;     /* sizeof(lol_mask_options) */
  int32_t reference_radius; /* r_ref >= 0; -1 (default) = chosen at finalize from the data seen */
  float reference_quantile; /* (0, 1]: quantile of the per-transition radii for r_ref = -1 (0.9) */
  float rate_lo, rate_hi;   /* 0 <= rho_lo < rho_hi <= 1: 0.02, 0.15 */
  float min_value;          /* m_min in [0, 1]: 0 */
  int64_t min_count;        /* >= 0: 8; pixels with fewer edge events keep M = 1 */
} lol_mask_options;

LOL_API void lol_mask_options_default(lol_mask_options* options);
LOL_API int lol_mask_estimator_create(const lol_mask_options* options, int64_t height,
                                      int64_t width, lol_mask_estimator** out);
LOL_API void lol_mask_estimator_destroy(lol_mask_estimator* estimator); /* NULL is fine */
/* Adds B transitions prev[b] -> next[b]; shape's height and width must be the estimator's. */
LOL_API int lol_mask_estimator_add(lol_mask_estimator* estimator, const lol_options* options,
                                   const lol_shape* shape, const float* prev, const float* next);
/* Adds from's counts into into's; same size and options. */
LOL_API int lol_mask_estimator_merge(lol_mask_estimator* into, const lol_mask_estimator* from);
/* The versioned binary form. buffer NULL: *size = the bytes needed. Otherwise capacity must be at
 * least that (else LOL_ERR_INVALID_ARGUMENT, nothing written) and *size = the bytes written. */
LOL_API int lol_mask_estimator_save(const lol_mask_estimator* estimator, void* buffer,
                                    size_t capacity, size_t* size);
/* A truncated, corrupted or foreign buffer gives LOL_ERR_INVALID_ARGUMENT; it is never read past
 * size bytes. */
LOL_API int lol_mask_estimator_load(const void* buffer, size_t size, lol_mask_estimator** out);
/* M (height * width, row-major) and the reference radius used (or NULL). */
LOL_API int lol_mask_estimator_finalize(const lol_mask_estimator* estimator, float* mask,
                                        int32_t* reference_radius);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* LOL_LOL_H */
