// lol::MaskEstimator and its C ABI: the HUD of a synthetic game is masked while its play field is
// kept; merging shards in any order equals one pass; save/load is bitwise; damaged buffers fail.
#include <gtest/gtest.h>

#include <lol/lol.h>
#include <lol/edges.hpp>
#include <lol/error.hpp>
#include <lol/static_mask.hpp>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <random>

#include "reference.hpp"
#include "synthetic_game.hpp"

namespace {

using lol_examples::GameOptions;
using lol_examples::Rect;
using lol_examples::SyntheticGame;

struct Episode {
  SyntheticGame game;
  int64_t steps;
  std::vector<float> frames;
  Episode(const GameOptions& o, int64_t n) : game(o), steps(n), frames(game.episode(n)) {}
  static lol::Shape transitions(int64_t count) {
    return {count, SyntheticGame::kChannels, 56, 56, lol::Layout::nchw};
  }
  const float* frame(int64_t t) const { return frames.data() + t * game.frame_size(); }
};

// Adds transitions [first, first + count) of the episode.
void add(lol::MaskEstimator& m, const Episode& e, int64_t first, int64_t count) {
  m.add({}, Episode::transitions(count), e.frame(first), e.frame(first + 1));
}

TEST(StaticMask, HudIsMaskedAndThePlayFieldKept) {
  const Episode e(GameOptions{}, 301);
  lol::MaskEstimator m({}, 56, 56);
  for (int64_t t = 0; t < 300; t += 50)
    add(m, e, t, 50);
  int32_t r_ref = -1;
  const std::vector<float> mask = m.finalize(&r_ref);
  EXPECT_EQ(m.transitions(), 300);
  // Where boundaries appear and vanish: pixels whose edge state changes in at least 5 % of the
  // transitions.
  std::vector<int> toggles(56 * 56, 0);
  std::vector<uint8_t> was_edge(56 * 56, 0);
  std::vector<float> e_frame(e.game.frame_size());
  for (int64_t t = 0; t < 301; ++t) {
    lol::edges({}, {1, 3, 56, 56, lol::Layout::nchw}, e.frame(t), e_frame.data());
    for (int64_t p = 0; p < 56 * 56; ++p) {
      bool edge = false;
      for (int64_t c = 0; c < 3; ++c)
        edge |= e_frame[c * 56 * 56 + p] > 0.0f;
      if (t > 0 && edge != (was_edge[p] != 0)) ++toggles[p];
      was_edge[p] = edge;
    }
  }
  const Rect score = e.game.score_region(), indicator = e.game.indicator_region(),
             field = e.game.play_field();
  double score_sum = 0.0, indicator_sum = 0.0, field_min = 1.0;
  int64_t score_n = 0, indicator_n = 0;
  for (int64_t i = 0; i < 56; ++i) {
    for (int64_t j = 0; j < 56; ++j) {
      const float v = mask[i * 56 + j];
      const bool edgy = toggles[i * 56 + j] >= 15;
      if (score.contains(i, j) && edgy) {
        score_sum += v;
        ++score_n;
      }
      if (indicator.contains(i, j) && edgy) {
        indicator_sum += v;
        ++indicator_n;
      }
      if (field.contains(i, j)) field_min = std::min<double>(field_min, v);
    }
  }
  // Measured with the defaults (rate_lo 0.02, rate_hi 0.15): score 0.29, indicator 0.01, field 1.
  EXPECT_EQ(r_ref, 2) << "the sprites' speed";
  ASSERT_GT(score_n, 50);
  ASSERT_GT(indicator_n, 20);
  EXPECT_LT(score_sum / score_n, 0.5) << "the score counter's boundaries are masked";
  EXPECT_LT(indicator_sum / indicator_n, 0.5) << "the blinking indicator is masked";
  EXPECT_GT(field_min, 0.9) << "every pixel of the play field is kept";
}

// The limit of choosing r_ref from the data: when HUD changes occur in more transitions than
// 1 - reference_quantile, their distance becomes r_ref and they are no longer violations.
TEST(StaticMask, FrequentHudChangesRaiseTheReferenceRadius) {
  GameOptions often;
  often.score_period = 4;  // a quarter of the transitions change the score
  const Episode e(often, 201);
  lol::MaskEstimator m({}, 56, 56);
  add(m, e, 0, 200);
  int32_t r_ref = -1;
  m.finalize(&r_ref);
  EXPECT_GT(r_ref, 2);
  // Given the motion's radius instead, the estimator masks the HUD again.
  lol::MaskOptions given;
  given.reference_radius = 2;
  lol::MaskEstimator fixed(given, 56, 56);
  add(fixed, e, 0, 200);
  const auto mask = fixed.finalize(&r_ref);
  EXPECT_EQ(r_ref, 2);
  const Rect indicator = e.game.indicator_region();
  float lowest = 1.0f;
  for (int64_t i = 0; i < 56; ++i)
    for (int64_t j = 0; j < 56; ++j)
      if (indicator.contains(i, j)) lowest = std::min(lowest, mask[i * 56 + j]);
  EXPECT_LT(lowest, 0.5f);
}

// reference_radius = -1 keeps, per pixel, the histogram of violation distances: finalize gives
// exactly what an estimator told that radius up front gives, in one pass.
TEST(StaticMask, OnePassEqualsAGivenReferenceRadius) {
  const Episode e(GameOptions{}, 161);
  lol::MaskEstimator chosen({}, 56, 56);
  add(chosen, e, 0, 160);
  int32_t r_ref = -1;
  const auto from_data = chosen.finalize(&r_ref);
  for (int32_t r : {r_ref, 0, 1, 3, 7}) {
    lol::MaskOptions o;
    o.reference_radius = r;
    lol::MaskEstimator fixed(o, 56, 56);
    add(fixed, e, 0, 160);
    int32_t used = -1;
    const auto direct = fixed.finalize(&used);
    EXPECT_EQ(used, r);
    if (r == r_ref) {
      EXPECT_EQ(direct, from_data) << "bitwise";
    }
  }
}

TEST(StaticMask, ShardsMergedInAnyOrderEqualOnePass) {
  GameOptions o;
  o.seed = 5;
  const Episode e(o, 241);
  lol::MaskEstimator whole({}, 56, 56);
  add(whole, e, 0, 240);
  // Six shards of 40 transitions, merged in several orders; also added in uneven batches.
  std::vector<lol::MaskEstimator> shards;
  for (int k = 0; k < 6; ++k) {
    shards.emplace_back(lol::MaskOptions{}, 56, 56);
    add(shards.back(), e, 40 * k, 17);
    add(shards.back(), e, 40 * k + 17, 23);
  }
  std::vector<int> order(6);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(2);
  for (int trial = 0; trial < 4; ++trial) {
    std::shuffle(order.begin(), order.end(), rng);
    lol::MaskEstimator merged({}, 56, 56);
    for (int k : order)
      merged.merge(shards[k]);
    int32_t r1 = -1, r2 = -2;
    EXPECT_EQ(merged.finalize(&r1), whole.finalize(&r2));
    EXPECT_EQ(r1, r2);
    EXPECT_EQ(merged.save(), whole.save()) << "the same counts save to the same bytes";
    EXPECT_EQ(merged.transitions(), 240);
  }
  // A tree of merges too.
  lol::MaskEstimator left = shards[0], right = shards[3];
  left.merge(shards[1]);
  left.merge(shards[2]);
  right.merge(shards[5]);
  right.merge(shards[4]);
  right.merge(left);
  EXPECT_EQ(right.save(), whole.save());
}

TEST(StaticMask, SaveLoadRoundTripIsBitwise) {
  const Episode e(GameOptions{}, 81);
  for (int32_t r : {-1, 2}) {
    lol::MaskOptions o;
    o.reference_radius = r;
    o.min_count = 3;
    lol::MaskEstimator m(o, 56, 56);
    add(m, e, 0, 80);
    const auto bytes = m.save();
    const lol::MaskEstimator loaded = lol::MaskEstimator::load(bytes.data(), bytes.size());
    EXPECT_EQ(loaded.save(), bytes);
    EXPECT_EQ(loaded.finalize(), m.finalize());
    EXPECT_EQ(loaded.transitions(), 80);
    EXPECT_EQ(loaded.options().min_count, 3);
    // Loading, adding more, and saving equals adding everything to the original.
    lol::MaskEstimator more = loaded;
    add(more, e, 0, 10);
    add(m, e, 0, 10);
    EXPECT_EQ(more.save(), m.save());
  }
}

TEST(StaticMask, DamagedBuffersAreRejected) {
  const Episode e(GameOptions{}, 11);
  lol::MaskEstimator m({}, 56, 56);
  add(m, e, 0, 10);
  const auto bytes = m.save();
  for (size_t cut :
       {size_t{0}, size_t{7}, size_t{8}, size_t{20}, bytes.size() / 2, bytes.size() - 1}) {
    std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    EXPECT_THROW(lol::MaskEstimator::load(prefix.data(), prefix.size()), lol::Error) << cut;
  }
  for (size_t at : {size_t{0}, size_t{9}, size_t{30}, bytes.size() / 3, bytes.size() - 3}) {
    auto flipped = bytes;
    flipped[at] ^= 0x10;
    try {
      lol::MaskEstimator::load(flipped.data(), flipped.size());
      ADD_FAILURE() << "a flipped byte at " << at << " was accepted";
    } catch (const lol::Error& err) {
      EXPECT_EQ(err.status(), lol::Status::invalid_argument);
    }
  }
}

// DESIGN.md's counts done by hand: e[p] the transitions in which p is an edge of prev or next,
// v[p] those in which it is a violation at r (an edge of next outside Dilate_r(supp E(prev)), or
// of prev outside Dilate_r(supp E(next)), in some channel), each window searched pixel by pixel.
std::vector<float> MaskByHand(const lol::MaskOptions& o, int64_t batch, int64_t channels, int64_t h,
                              int64_t w, const std::vector<float>& prev,
                              const std::vector<float>& next, int32_t r) {
  const lol::Shape shape{batch, channels, h, w, lol::Layout::nchw};
  std::vector<float> e_prev(prev.size()), e_next(next.size());
  lol::edges({}, shape, prev.data(), e_prev.data());
  lol::edges({}, shape, next.data(), e_next.data());
  // Dilate_r of a plane's support (ref::dilate_plane, a window searched pixel by pixel).
  auto cone = [&](const float* e) {
    std::vector<double> support(static_cast<size_t>(h * w)), dilated(support.size());
    for (size_t p = 0; p < support.size(); ++p)
      support[p] = e[p] > 0.0f ? 1.0 : 0.0;
    ref::dilate_plane(support.data(), h, w, r, dilated.data(), nullptr);
    return dilated;
  };
  std::vector<int64_t> e(static_cast<size_t>(h * w)), v(e.size());
  for (int64_t b = 0; b < batch; ++b) {
    std::vector<bool> edge(e.size()), violation(e.size());
    for (int64_t c = 0; c < channels; ++c) {
      const float* a = e_prev.data() + (b * channels + c) * h * w;
      const float* z = e_next.data() + (b * channels + c) * h * w;
      const std::vector<double> cone_a = cone(a), cone_z = cone(z);
      for (size_t p = 0; p < e.size(); ++p) {
        edge[p] = edge[p] || a[p] > 0.0f || z[p] > 0.0f;
        violation[p] =
            violation[p] || (z[p] > 0.0f && cone_a[p] == 0.0) || (a[p] > 0.0f && cone_z[p] == 0.0);
      }
    }
    for (size_t p = 0; p < e.size(); ++p) {
      e[p] += edge[p];
      v[p] += violation[p];
    }
  }
  std::vector<float> mask(e.size(), 1.0f);
  for (size_t p = 0; p < e.size(); ++p) {
    if (e[p] == 0 || e[p] < o.min_count) continue;
    const double rate = static_cast<double>(v[p]) / static_cast<double>(e[p]);
    const double m = 1.0 - (rate - o.rate_lo) / (o.rate_hi - o.rate_lo);
    mask[p] = static_cast<float>(std::clamp(m, static_cast<double>(o.min_value), 1.0));
  }
  return mask;
}

TEST(StaticMask, CountsAreDesignsFormulaAtEveryReferenceRadius) {
  // Sprites that move, and some that appear from (or vanish into) a frame without any edge:
  // then every edge of the other frame is a violation at every r, r >= max(H, W) included.
  std::mt19937 rng(3);
  for (const auto& [h, w] : {std::pair<int64_t, int64_t>{12, 12}, {9, 17}, {40, 7}}) {
    const int64_t batch = 10, channels = 2, plane = h * w;
    std::vector<float> prev(static_cast<size_t>(batch * channels * plane), -1.0f), next(prev);
    for (int64_t b = 0; b < batch; ++b) {
      for (int64_t c = 0; c < channels; ++c) {
        float* p = prev.data() + (b * channels + c) * plane;
        float* q = next.data() + (b * channels + c) * plane;
        const int64_t kind = static_cast<int64_t>(rng() % 4);  // 0: appears, 1: vanishes
        const int64_t i0 = rng() % h, j0 = rng() % w, dy = rng() % 5, dx = rng() % 3;
        for (int64_t i = i0; i < std::min(h, i0 + 3); ++i) {
          for (int64_t j = j0; j < std::min(w, j0 + 4); ++j) {
            if (kind != 0) p[i * w + j] = 1.0f;
            if (kind != 1 && i + dy < h && j + dx < w) q[(i + dy) * w + j + dx] = 1.0f;
          }
        }
      }
    }
    const lol::Shape shape{batch, channels, h, w, lol::Layout::nchw};
    const int32_t full = static_cast<int32_t>(std::max(h, w));
    for (int32_t r_ref : {-1, 0, 1, 2, full - 1, full, full + 5}) {
      for (float quantile : {0.5f, 1.0f}) {
        lol::MaskOptions o;
        o.reference_radius = r_ref;
        o.reference_quantile = quantile;
        o.min_count = 1;
        lol::MaskEstimator estimator(o, h, w);
        estimator.add({}, shape, prev.data(), next.data());
        int32_t used = -1;
        const std::vector<float> mask = estimator.finalize(&used);
        if (r_ref >= 0) {
          EXPECT_EQ(used, r_ref);
        }
        EXPECT_EQ(mask, MaskByHand(o, batch, channels, h, w, prev, next, used))
            << h << " x " << w << ", r_ref " << r_ref << " (used " << used << "), quantile "
            << quantile;
      }
    }
  }
}

TEST(StaticMask, BadArgumentsThrow) {
  lol::MaskOptions o;
  o.rate_lo = 0.5f;
  o.rate_hi = 0.4f;
  EXPECT_THROW(lol::MaskEstimator(o, 8, 8), lol::Error);
  EXPECT_THROW(lol::MaskEstimator({}, 0, 8), lol::Error);
  lol::MaskEstimator a({}, 8, 8), b({}, 8, 9);
  EXPECT_THROW(a.merge(b), lol::Error);
  lol::MaskOptions other;
  other.min_count = 2;
  lol::MaskEstimator c(other, 8, 8);
  EXPECT_THROW(a.merge(c), lol::Error);
  std::vector<float> frames(2 * 3 * 8 * 9, 0.0f);
  try {
    a.add({}, {1, 3, 8, 9, lol::Layout::nchw}, frames.data(), frames.data());
    FAIL();
  } catch (const lol::Error& err) {
    EXPECT_EQ(err.status(), lol::Status::shape);
    EXPECT_NE(std::string(err.what()).find("shape.width = 9"), std::string::npos) << err.what();
  }
  EXPECT_EQ(a.transitions(), 0);
}

TEST(StaticMask, AMovedFromEstimatorThrowsAndCanBeAssignedAgain) {
  lol::MaskEstimator a({}, 8, 8);
  lol::MaskEstimator b = std::move(a);
  EXPECT_EQ(b.height(), 8);
  std::vector<float> frames(3 * 64, 0.0f);
  try {
    (void)a.height();  // NOLINT(bugprone-use-after-move): what is tested
    FAIL();
  } catch (const lol::Error& err) {
    EXPECT_EQ(err.status(), lol::Status::invalid_argument);
    EXPECT_STREQ(err.what(),
                 "lol::MaskEstimator::height: the estimator was moved from: assign an estimator "
                 "to it first");
  }
  EXPECT_THROW((void)a.width(), lol::Error);
  EXPECT_THROW((void)a.transitions(), lol::Error);
  EXPECT_THROW((void)a.options(), lol::Error);
  EXPECT_THROW(a.add({}, {1, 3, 8, 8, lol::Layout::nchw}, frames.data(), frames.data()),
               lol::Error);
  EXPECT_THROW(a.merge(b), lol::Error);
  EXPECT_THROW(b.merge(a), lol::Error);
  EXPECT_THROW(a.finalize(), lol::Error);
  EXPECT_THROW(a.save(), lol::Error);
  lol::MaskEstimator c(a);  // a copy of nothing is nothing
  EXPECT_THROW((void)c.height(), lol::Error);
  b.add({}, {1, 3, 8, 8, lol::Layout::nchw}, frames.data(), frames.data());
  a = b;
  EXPECT_EQ(a.transitions(), 1);
  EXPECT_EQ(a.save(), b.save());
}
}  // namespace
