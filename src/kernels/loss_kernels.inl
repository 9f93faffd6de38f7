// The elementwise part of the locality loss (lol/loss.hpp) on one plane: the two masked sums and,
// for the gradient, the seeds that the backward pass routes. Included by target_impl.inl inside a
// per-target namespace.

// Sums are taken in blocks of this many pixels (a multiple of every vector width), each block in
// float lanes and the blocks in double, so that large planes keep their precision.
constexpr int64_t kSumBlock = 1024;

// kUnitKappa: kappa is 1 (the default), and x / kappa is x itself, bit for bit: the three
// divisions per pixel, most of this pass's time, are left out.
template <bool kUnitKappa>
inline LossSums loss_terms_kappa(const float* e_pred, const float* e_prev, const float* d_prev,
                                 float* d_pred, const float* mask, int64_t count, float kappa,
                                 float seed_floor, float* g) noexcept {
  LossSums sums;
  // One pixel: the emerge and vanish contributions, and the gradient seeds when g is given.
  auto pixel = [&](auto ops, int64_t p, auto& emerge, auto& vanish) {
    using O = decltype(ops);
    const auto one = O::set(1.0f), k = O::set(kappa);
    auto over_kappa = [&](auto v) {
      if constexpr (kUnitKappa) {
        return v;
      } else {
        return v / k;
      }
    };
    const auto m = mask ? O::load(mask + p) : one;
    const auto emerge_weight = m * (one - O::min(over_kappa(O::load(d_prev + p)), one));
    const auto presence_arg = over_kappa(O::load(d_pred + p));
    const auto vanish_weight = O::load(e_prev + p) * m;
    emerge = emerge + O::load(e_pred + p) * emerge_weight;
    vanish = vanish + vanish_weight * (one - O::min(presence_arg, one));
    if (g) {
      O::store(g + p, emerge_weight);
      // d/dv (1 - min(1, v/kappa)) = -1/kappa below the cone's saturation, 0 at and above it.
      // Raised to seed_floor, so that 1/kappa's overflow (a subnormal kappa) and the seeds
      // routed to one arg-max stay finite through both backward passes: no inf * 0 = NaN.
      const auto seed = O::max(O::set(0.0f) - over_kappa(vanish_weight), O::set(seed_floor));
      O::store(d_pred + p, O::select(presence_arg < one, seed, O::set(0.0f)));
    }
  };
  for (int64_t start = 0; start < count; start += kSumBlock) {
    const int64_t end = min_i64(start + kSumBlock, count);
    auto emerge = V::set(0.0f), vanish = V::set(0.0f);
    float emerge_tail = 0.0f, vanish_tail = 0.0f;
    int64_t p = start;
    if constexpr (V::width > 1) {
      for (; p + V::width <= end; p += V::width)
        pixel(V{}, p, emerge, vanish);
    }
    for (; p < end; ++p)
      pixel(ScalarOps{}, p, emerge_tail, vanish_tail);
    sums.emerge += static_cast<double>(V::sum(emerge)) + static_cast<double>(emerge_tail);
    sums.vanish += static_cast<double>(V::sum(vanish)) + static_cast<double>(vanish_tail);
  }
  return sums;
}

inline LossSums loss_terms_plane(const float* e_pred, const float* e_prev, const float* d_prev,
                                 float* d_pred, const float* mask, int64_t count, float kappa,
                                 float seed_floor, float* g) noexcept {
  if (kappa == 1.0f) {
    return loss_terms_kappa<true>(e_pred, e_prev, d_prev, d_pred, mask, count, kappa, seed_floor,
                                  g);
  }
  return loss_terms_kappa<false>(e_pred, e_prev, d_prev, d_pred, mask, count, kappa, seed_floor, g);
}
