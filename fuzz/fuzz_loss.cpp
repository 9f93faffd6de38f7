// lol_loss with fuzzed shapes, options, radii, sigma, mask, data, and which outputs are asked
// for (or aliased onto an input). Checks: no sanitizer report; a failure writes nothing and names
// lol_loss; a shape no buffer can have is refused; on success with sane options and either
// check_finite on or finite, in-range inputs every result is finite and >= 0 (the gradient
// finite), and the other layout and another thread count give the same bits.
#include "fuzz_common.hpp"

using namespace lol_fuzz;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Input in(data, size);
  bool sane = false;
  lol_options o = options(in, &sane);
  const Shape s = shape(in, 3, 3, 20);
  if (!s.callable()) return 0;
  const int64_t n = s.storage();
  const int64_t batch = s.must_fail() ? kSmall : s.shape.batch;
  const int64_t plane = s.must_fail() ? kSmall : s.shape.height * s.shape.width;

  std::vector<float> pred(static_cast<size_t>(n)), prev(static_cast<size_t>(n));
  bool bounded_pred = false, bounded_prev = false;
  fill(in, pred, o.value_lo, o.value_hi, &bounded_pred);
  fill(in, prev, o.value_lo, o.value_hi, &bounded_prev);
  std::vector<int32_t> radius(static_cast<size_t>(batch));
  for (int32_t& r : radius)
    r = in.integer(0, 12);
  const uint8_t optional = in.byte();
  std::vector<float> sigma, mask;
  bool sane_sigma = true;
  if (optional & 1) {
    sigma.resize(static_cast<size_t>(batch));
    for (float& v : sigma) {
      v = in.number(0.0f, 2.0f);
      sane_sigma = sane_sigma && v <= 1e3f;
    }
  }
  if (optional & 2) {
    mask.resize(static_cast<size_t>(plane));
    for (float& v : mask)
      v = in.number(0.0f, 1.0f);
  }
  std::vector<float> loss = sentinels(1), emerge = sentinels(batch), vanish = sentinels(batch),
                     grad = sentinels(n);
  float* grad_arg = (optional & 16) ? nullptr : grad.data();
  float* loss_arg = loss.data();
  const std::vector<float> pred_before = pred;
  bool aliased = false;
  if ((optional & 0xe0) == 0xe0) {
    grad_arg = pred.data();  // an output over an input: must be refused
    aliased = true;
  } else if ((optional & 0xe0) == 0xc0) {
    loss_arg = nullptr;
  }

  const int status = lol_loss(
      &o, &s.shape, pred.data(), prev.data(), mask.empty() ? nullptr : mask.data(), radius.data(),
      sigma.empty() ? nullptr : sigma.data(), loss_arg, (optional & 4) ? nullptr : emerge.data(),
      (optional & 8) ? nullptr : vanish.data(), grad_arg);
  check_status(status, "lol_loss");
  if (s.must_fail() || aliased || loss_arg == nullptr) {
    require(status != LOL_OK, "accepted a call it must refuse");
  }
  if (status != LOL_OK) {
    require(untouched(loss.data(), 1) && untouched(emerge.data(), batch) &&
                untouched(vanish.data(), batch) && untouched(grad.data(), n),
            "a failed call wrote an output");
    require(same_bits(pred, pred_before), "a failed call wrote an input");
    return 0;
  }

  const bool terms = !(optional & 4) && !(optional & 8);
  // With check_finite on, any frames it accepts (within +-2^124) give finite results.
  if (sane && sane_sigma && (o.check_finite || (bounded_pred && bounded_prev))) {
    require(std::isfinite(loss[0]) && loss[0] >= 0.0f, "loss not finite or negative",
            std::to_string(loss[0]));
    if (terms) {
      for (int64_t b = 0; b < batch; ++b) {
        require(std::isfinite(emerge[b]) && emerge[b] >= 0.0f && std::isfinite(vanish[b]) &&
                    vanish[b] >= 0.0f,
                "emerge or vanish not finite or negative");
      }
    }
    if (grad_arg) require(all_finite(grad.data(), n), "gradient not finite");
  }

  // The other layout, on one thread (or all cores): the same bits.
  if (!terms || grad_arg == nullptr) return 0;
  lol_shape t = s.shape;
  t.layout = s.shape.layout == LOL_LAYOUT_NCHW ? LOL_LAYOUT_NHWC : LOL_LAYOUT_NCHW;
  o.num_threads = o.num_threads == 1 ? 0 : 1;
  const std::vector<float> pred_t = other_layout(pred, s.shape),
                           prev_t = other_layout(prev, s.shape);
  std::vector<float> loss2(1), emerge2(static_cast<size_t>(batch)),
      vanish2(static_cast<size_t>(batch)), grad2(static_cast<size_t>(n));
  const int again =
      lol_loss(&o, &t, pred_t.data(), prev_t.data(), mask.empty() ? nullptr : mask.data(),
               radius.data(), sigma.empty() ? nullptr : sigma.data(), loss2.data(), emerge2.data(),
               vanish2.data(), grad2.data());
  require(again == LOL_OK, "the other layout failed");
  require(same_bits(loss, loss2) && same_bits(emerge, emerge2) && same_bits(vanish, vanish2),
          "the other layout or thread count gives other terms");
  require(same_bits(grad, other_layout(grad2, t)),
          "the other layout or thread count gives another gradient");
  return 0;
}
