// The Lieb-Robinson locality loss, value and gradient in one pass over the planes
// (lol/loss.hpp). The elementwise kernel is in src/kernels/loss_kernels.inl.
//
// Per (sample, channel) plane, in a per-thread workspace of a few (H, W) planes:
//   E(prev) -> Dilate_r -> d_prev          E(pred) (+ gx*q, gy*q) -> Dilate_r (+ arg-max) -> d_pred
//   sums of the emerge and vanish terms; for the gradient, dL/dE(pred) = emerge weight + the vanish
//   seeds through the dilation's backward, then through E's vector-Jacobian product, scaled by
//   lambda / B * w_b * N.
// Nothing of full (B, C, H, W) size is materialised besides the caller's grad_pred.
#include "lol/loss.hpp"

#include <cfloat>
#include <new>

#include "api.hpp"
#include "check.hpp"
#include "dispatch.hpp"
#include "parallel.hpp"
#include "planes.hpp"
#include "workspace.hpp"

namespace lol {
namespace detail {

namespace {

void check_loss_inputs(const char* api, const Options& options, const Shape& shape,
                       const LossInputs& in, const LossOutputs& out, const float* loss_out) {
  check_options(api, options);
  const int64_t count = check_shape(api, shape);
  check_not_null(api, in.pred, "pred");
  check_not_null(api, in.prev, "prev");
  check_not_null(api, in.radius, "radius");
  check_not_null(api, loss_out, "loss");
  const int64_t b = shape.batch, n = shape.height * shape.width;
  const int64_t f = sizeof(float);
  check_no_overlap(api,
                   {{loss_out, f, "loss"},
                    {out.emerge, b * f, "emerge"},
                    {out.vanish, b * f, "vanish"},
                    {out.grad_pred, count * f, "grad_pred"}},
                   {{in.pred, count * f, "pred"},
                    {in.prev, count * f, "prev"},
                    {in.mask, n * f, "mask"},
                    {in.radius, b * static_cast<int64_t>(sizeof(int32_t)), "radius"},
                    {in.sigma, b * f, "sigma"}});
  for (int64_t k = 0; k < b; ++k) {
    if (in.radius[k] < 0) {
      fail(
          Status::invalid_argument, api,
          "radius[" + std::to_string(k) + "] = " + std::to_string(in.radius[k]) + ", must be >= 0");
    }
  }
  if (options.check_finite) {
    const int workers = worker_count(options.num_threads, shape.batch * shape.channels);
    check_frame(api, in.pred, count, "pred", workers);
    check_frame(api, in.prev, count, "prev", workers);
    if (in.sigma) check_finite(api, in.sigma, b, "sigma");
  }
  check_mask_values(api, in.mask, n, options.check_finite);
  if (in.sigma) {
    for (int64_t k = 0; k < b; ++k) {
      if (!(in.sigma[k] >= 0.0f)) {
        fail(Status::invalid_argument, api,
             "sigma[" + std::to_string(k) + "] = " + show(in.sigma[k]) + ", must be >= 0");
      }
    }
  }
}

// The vanish seeds' floor. At most `routes` seeds reach one pixel (the outputs whose windows hold
// it), each of magnitude at most 1 / kappa; E's backward multiplies their sum by at most
// ramp_scale and adds up fewer than 32 such products. Seeds at or above this floor keep all of
// that under FLT_MAX / 8. Only 1 / kappa beyond about 1e34 reaches it (kappa under 6e-35 at r = 4
// with the default range).
float seed_floor(const kernels::EdgeParams& params, int64_t h, int64_t w, int64_t r) {
  const int64_t side = 2 * r + 1;  // r < 2^31
  const double routes = static_cast<double>(side < h ? side : h) * (side < w ? side : w);
  const double ramp = params.ramp_scale > 1.0f ? params.ramp_scale : 1.0;
  return static_cast<float>(-static_cast<double>(FLT_MAX) / (256.0 * routes * ramp));
}

}  // namespace

float loss(const char* api, const Options& options, const Shape& shape, const LossInputs& in,
           const LossOutputs& out, const float* loss_slot) {
  const float local_slot = 0.0f;  // the C++ API returns L: nothing of the caller's to check
  check_loss_inputs(api, options, shape, in, out, loss_slot ? loss_slot : &local_slot);

  const int64_t batch = shape.batch, channels = shape.channels;
  const int64_t h = shape.height, w = shape.width, n = h * w;
  const int64_t items = batch * channels;
  const double norm =
      options.reduction == Reduction::mean ? 1.0 / static_cast<double>(channels * n) : 1.0;

  // Per call: the planes' sums, w_b, and the gradient's scale lambda / B * w_b * N, from the
  // workspace pool (doubles first, so that they are aligned).
  const Workspace per_call(api, 1, {4 * items + 2 * batch + batch});
  auto* sums = reinterpret_cast<kernels::LossSums*>(per_call.get(0));
  for (int64_t item = 0; item < items; ++item)
    new (sums + item) kernels::LossSums{};  // zero: skipped samples keep these
  double* weight = reinterpret_cast<double*>(sums + items);
  float* scale = reinterpret_cast<float*>(weight + batch);
  for (int64_t b = 0; b < batch; ++b) {
    weight[b] = 1.0;
    if (in.sigma) {
      const double ratio = static_cast<double>(in.sigma[b]) / options.sigma_gate;
      weight[b] = ratio < 1.0 ? 1.0 - ratio : 0.0;
    }
    scale[b] = static_cast<float>(options.lambda / static_cast<double>(batch) * weight[b] * norm);
  }
  // A sample whose terms nobody asked for and whose weight is 0 costs nothing.
  const bool want_terms = out.emerge != nullptr || out.vanish != nullptr;
  auto skip = [&](int64_t b) {
    return !want_terms && (weight[b] == 0.0 || options.lambda == 0.0f);
  };

  const bool grad = out.grad_pred != nullptr;
  const Planes planes(shape);
  const bool copies = !planes.contiguous();
  int64_t max_radius = 0;
  for (int64_t b = 0; b < batch; ++b)
    max_radius = in.radius[b] > max_radius ? in.radius[b] : max_radius;
  int64_t scratch = kernels::dilate_scratch(h, w, max_radius);
  if (kernels::edges_scratch(w) > scratch) scratch = kernels::edges_scratch(w);
  if (grad && kernels::edges_backward_scratch(w) > scratch) {
    scratch = kernels::edges_backward_scratch(w);
  }
  if (grad && kernels::dilate_backward_scratch(h, w, max_radius) > scratch) {
    scratch = kernels::dilate_backward_scratch(h, w, max_radius);
  }
  // e_prev, d_prev, e_pred, d_pred; for the gradient gxq, gyq, argcol, argrow, g; NHWC copies.
  const int workers = worker_count(options.num_threads, items);
  const Workspace ws(api, workers,
                     {4 * n, grad ? 5 * n : 0, copies ? (grad ? 3 : 2) * n : 0, scratch});

  const auto params = edge_params(options);
  const auto& k = kernels();
  parallel_for(items, workers, [&](int64_t item, int worker) {
    const int64_t b = item / channels;
    float* grad_copy = nullptr;
    float* grad_plane = nullptr;
    if (skip(b)) {
      if (grad) {
        grad_plane = planes.target(out.grad_pred, item, ws.get(worker));
        for (int64_t p = 0; p < n; ++p)
          grad_plane[p] = 0.0f;
        planes.write(grad_plane, out.grad_pred, item);
      }
      return;
    }
    float* e_prev = ws.get(worker);
    float* d_prev = e_prev + n;
    float* e_pred = d_prev + n;
    float* d_pred = e_pred + n;
    float* gxq = d_pred + n;
    float* gyq = gxq + (grad ? n : 0);
    float* argcol = gyq + (grad ? n : 0);
    float* argrow = argcol + (grad ? n : 0);
    float* g = argrow + (grad ? n : 0);
    float* copy = g + (grad ? n : 0);
    float* tmp = copy + (copies ? (grad ? 3 : 2) * n : 0);
    grad_copy = copy + 2 * n;

    const int64_t r = in.radius[b];
    const float* prev = planes.read(in.prev, item, copy);
    const float* pred = planes.read(in.pred, item, copy + n);
    k.edges(params, prev, h, w, e_prev, nullptr, nullptr, tmp);
    k.dilate(e_prev, h, w, r, d_prev, nullptr, nullptr, tmp);
    k.edges(params, pred, h, w, e_pred, grad ? gxq : nullptr, grad ? gyq : nullptr, tmp);
    k.dilate(e_pred, h, w, r, d_pred, grad ? argcol : nullptr, grad ? argrow : nullptr, tmp);
    kernels::SeedListing listing{argrow, h, w, r, tmp};
    sums[item] =
        k.loss_terms(e_pred, e_prev, d_prev, d_pred, in.mask, n, options.cone_sharpness,
                     seed_floor(params, h, w, r), grad ? g : nullptr, grad ? &listing : nullptr);
    if (!grad) return;
    // d_pred now holds the vanish term's dL/dDilate(E(pred)); g the emerge term's dL/dE(pred).
    k.dilate_backward(argcol, argrow, d_pred, h, w, r, g, true, tmp, &listing);
    grad_plane = planes.target(out.grad_pred, item, grad_copy);
    k.edges_backward(params, g, gxq, gyq, h, w, scale[b], grad_plane, tmp);
    planes.write(grad_plane, out.grad_pred, item);
  });

  // Fixed order: channels within a sample, then samples.
  double total = 0.0;
  for (int64_t b = 0; b < batch; ++b) {
    double emerge = 0.0, vanish = 0.0;
    for (int64_t c = 0; c < channels; ++c) {
      emerge += sums[b * channels + c].emerge;
      vanish += sums[b * channels + c].vanish;
    }
    emerge *= norm;
    vanish *= norm;
    if (out.emerge) out.emerge[b] = static_cast<float>(emerge);
    if (out.vanish) out.vanish[b] = static_cast<float>(vanish);
    total += weight[b] * (emerge + vanish);
  }
  return static_cast<float>(options.lambda / static_cast<double>(batch) * total);
}

}  // namespace detail

float loss(const Options& options, const Shape& shape, const LossInputs& inputs,
           const LossOutputs& outputs) {
  return detail::loss("lol::loss", options, shape, inputs, outputs);
}

}  // namespace lol
