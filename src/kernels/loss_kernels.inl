// The elementwise part of the locality loss (lol/loss.hpp) on one plane: the two masked sums and,
// for the gradient, the seeds that the backward pass routes. Included by target_impl.inl inside a
// per-target namespace.

// Sums are taken in blocks of this many pixels (a multiple of every vector width), each block in
// float lanes and the blocks in double, so that large planes keep their precision.
constexpr int64_t kSumBlock = 1024;

inline LossSums loss_terms_plane(const float* e_pred, const float* e_prev, const float* d_prev,
                                 float* d_pred, const float* mask, int64_t count, float kappa,
                                 float* g) noexcept {
  LossSums sums;
  // One pixel: the emerge and vanish contributions, and the gradient seeds when g is given.
  auto pixel = [&](auto ops, int64_t p, auto& emerge, auto& vanish) {
    using O = decltype(ops);
    const auto one = O::set(1.0f), k = O::set(kappa);
    const auto m = mask ? O::load(mask + p) : one;
    const auto emerge_weight = m * (one - O::min(O::load(d_prev + p) / k, one));
    const auto presence_arg = O::load(d_pred + p) / k;
    const auto vanish_weight = O::load(e_prev + p) * m;
    emerge = emerge + O::load(e_pred + p) * emerge_weight;
    vanish = vanish + vanish_weight * (one - O::min(presence_arg, one));
    if (g) {
      O::store(g + p, emerge_weight);
      // d/dv (1 - min(1, v/kappa)) = -1/kappa below the cone's saturation, 0 at and above it.
      O::store(d_pred + p,
               O::select(presence_arg < one, O::set(0.0f) - vanish_weight / k, O::set(0.0f)));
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
