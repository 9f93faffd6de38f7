// The elementwise part of the locality loss (lol/loss.hpp) on one plane: the two masked sums and,
// for the gradient, the seeds that the backward pass routes. Included by target_impl.inl inside a
// per-target namespace.

// Sums are taken in blocks of this many pixels (a multiple of every vector width), each block in
// float lanes and the blocks in double, so that large planes keep their precision.
constexpr int64_t kSumBlock = 1024;

// kUnitKappa: kappa is 1 (the default), and x / kappa is x itself, bit for bit: the three
// divisions per pixel, most of this pass's time, are left out.
// kList (AVX-512, rows of whole vectors): the nonzero seeds are also listed for the dilation's
// backward as they are made (accumulate_listed in dilate_kernels.inl, whose rules decide how many
// rows), while each vector is in a register: the backward then does not read those rows of seeds
// again for them, nor branch on each of their vectors.
template <bool kUnitKappa, bool kList, bool kMask>
inline LossSums loss_terms_kappa(const float* e_pred, const float* e_prev, const float* d_prev,
                                 float* d_pred, const float* mask, int64_t count, float kappa,
                                 float seed_floor, float* g,
                                 [[maybe_unused]] SeedListing* listing) noexcept {
  LossSums sums;
  // One pixel: the emerge and vanish contributions, and the gradient seeds when g is given (which
  // it returns; zeros without g).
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
    // Without a mask m = 1, and x * 1 is x bit for bit: the products are left out, with the
    // branch on the mask for every vector (the loss at (32, 3, 64, 64), r = 4: 0.96-1.00x).
    auto masked = [&](auto v) {
      if constexpr (kMask) {
        return O::load(mask + p) * v;
      } else {
        return v;
      }
    };
    const auto emerge_weight = masked(one - O::min(over_kappa(O::load(d_prev + p)), one));
    const auto presence_arg = over_kappa(O::load(d_pred + p));
    const auto vanish_weight = masked(O::load(e_prev + p));
    emerge = emerge + O::load(e_pred + p) * emerge_weight;
    vanish = vanish + vanish_weight * (one - O::min(presence_arg, one));
    if (!g) return O::set(0.0f);
    O::store(g + p, emerge_weight);
    // d/dv (1 - min(1, v/kappa)) = -1/kappa below the cone's saturation, 0 at and above it.
    // Raised to seed_floor, so that 1/kappa's overflow (a subnormal kappa) and the seeds routed
    // to one arg-max stay finite through both backward passes: no inf * 0 = NaN.
    const auto seed = O::max(O::set(0.0f) - over_kappa(vanish_weight), O::set(seed_floor));
    const auto seeds = O::select(presence_arg < one, seed, O::set(0.0f));
    O::store(d_pred + p, seeds);
    return seeds;
  };
#ifdef LOL_TARGET_AVX512
  // The listing's place: row, column; it stops at a row's start where accumulate_listed's rules
  // would stop listing (limited) or add the lists (full), and the backward goes on from there.
  const int64_t h = kList ? listing->height : 0, w = kList ? listing->width : 0;
  const ListingLimits limits = kList ? listing_limits(h, w, listing->radius) : ListingLimits{};
  SeedLists lists = kList ? seed_lists(listing->slots, limits, 0) : SeedLists{};
  int64_t row = 0, column = 0;
  bool listing_on = kList;
  auto list = [&](V::F seeds, int64_t p) LOL_INLINE_LAMBDA {
    const __mmask16 nonzero = _mm512_cmpneq_ps_mask(seeds, _mm512_setzero_ps());
    if (nonzero != 0)
      list_nonzero(lists, seeds, nonzero, listing->argrow + (p - column), column, w, 0xffff);
    column += V::width;
    if (column < w) return;
    column = 0;
    ++row;
    listing_on = row < h && (limits.limited ? keep_listing(limits, lists.listed, row, h)
                                            : lists_take_a_row(limits, lists.listed, w));
    if (!listing_on) listing->rows = row;
  };
#else
  static_assert(!kList, "only AVX-512 lists the seeds");
  auto list = [](V::F, int64_t) {};
  constexpr bool listing_on = false;
#endif
  for (int64_t start = 0; start < count; start += kSumBlock) {
    const int64_t end = min_i64(start + kSumBlock, count);
    auto emerge = V::set(0.0f), vanish = V::set(0.0f);
    float emerge_tail = 0.0f, vanish_tail = 0.0f;
    int64_t p = start;
    if constexpr (V::width > 1) {
      if (kList) {  // while listing, then without its checks
        for (; listing_on && p + V::width <= end; p += V::width)
          list(pixel(V{}, p, emerge, vanish), p);
      }
      for (; p + V::width <= end; p += V::width)
        pixel(V{}, p, emerge, vanish);
    }
    for (; p < end; ++p)
      pixel(ScalarOps{}, p, emerge_tail, vanish_tail);
    sums.emerge += static_cast<double>(V::sum(emerge)) + static_cast<double>(emerge_tail);
    sums.vanish += static_cast<double>(V::sum(vanish)) + static_cast<double>(vanish_tail);
  }
#ifdef LOL_TARGET_AVX512
  if (kList) {
    if (listing_on) listing->rows = h;
    listing->listed = lists.listed;
  }
#endif
  return sums;
}

inline LossSums loss_terms_plane(const float* e_pred, const float* e_prev, const float* d_prev,
                                 float* d_pred, const float* mask, int64_t count, float kappa,
                                 float seed_floor, float* g, SeedListing* listing) noexcept {
  if (listing) listing->rows = listing->listed = 0;
  auto run = [&](auto unit_kappa, auto list_tag) {
    auto with_mask = [&](auto mask_tag) {
      return loss_terms_kappa<decltype(unit_kappa)::value, decltype(list_tag)::value,
                              decltype(mask_tag)::value>(e_pred, e_prev, d_prev, d_pred, mask,
                                                         count, kappa, seed_floor, g, listing);
    };
    return mask ? with_mask(std::true_type{}) : with_mask(std::false_type{});
  };
  using Yes = std::true_type;
  using No = std::false_type;
#ifdef LOL_TARGET_AVX512
  const bool list = g && listing && listing->width % V::width == 0 &&
                    listing_limits(listing->height, listing->width, listing->radius).enabled;
  if (list) return kappa == 1.0f ? run(Yes{}, Yes{}) : run(No{}, Yes{});
#endif
  return kappa == 1.0f ? run(Yes{}, No{}) : run(No{}, No{});
}
