// lol::estimate_light_cones on the synthetic game: sprites that move by a known number of pixels a
// step give exactly that radius, with the HUD masked out of the way.
#include <gtest/gtest.h>

#include <lol/error.hpp>
#include <lol/pipeline.hpp>

#include "reference.hpp"
#include "synthetic_game.hpp"

namespace {

using lol_examples::GameOptions;
using lol_examples::SyntheticGame;

struct Data {
  std::vector<std::vector<float>> frames;
  std::vector<lol::EpisodeView> views;
};

Data play(GameOptions o, int episodes, int64_t steps) {
  Data d;
  for (int e = 0; e < episodes; ++e) {
    o.seed = static_cast<uint32_t>(10 + e);
    SyntheticGame game(o);
    d.frames.push_back(game.episode(steps));
  }
  for (const auto& f : d.frames)
    d.views.push_back({f.data(), steps});
  return d;
}

TEST(Pipeline, EveryTransitionGivesTheKnownSpeed) {
  for (int speed = 1; speed <= 4; ++speed) {
    GameOptions o;
    o.hud = false;
    o.max_speed = speed;
    const Data d = play(o, 3, 60);
    lol::PipelineOptions po;
    po.batch = 25;  // batches that do not divide the episodes
    const auto cones =
        lol::estimate_light_cones(po, 3, o.height, o.width, lol::Layout::nchw, d.views);
    ASSERT_EQ(cones.radius.size(), 3u);
    for (const auto& episode : cones.radius) {
      ASSERT_EQ(episode.size(), 59u);
      for (int32_t r : episode)
        ASSERT_EQ(r, speed);
    }
    EXPECT_EQ(cones.dataset_radius, speed);
    EXPECT_EQ(cones.reference_radius, speed);
    for (float m : cones.mask)
      ASSERT_EQ(m, 1.0f) << "nothing to mask without a HUD";
  }
}

TEST(Pipeline, TheHudIsMaskedAndTheDatasetRadiusIsTheSpeed) {
  const GameOptions o;
  const Data d = play(o, 4, 200);
  const auto with = lol::estimate_light_cones({}, 3, o.height, o.width, lol::Layout::nchw, d.views);
  lol::PipelineOptions no_mask;
  no_mask.use_mask = false;
  const auto without =
      lol::estimate_light_cones(no_mask, 3, o.height, o.width, lol::Layout::nchw, d.views);
  EXPECT_EQ(with.reference_radius, 2);
  EXPECT_EQ(with.dataset_radius, 2);
  // Without the mask every score change and indicator blink sets r_t far above the motion.
  const int64_t exact_with = with.histogram.count(2);
  const int64_t exact_without = without.histogram.count(2);
  EXPECT_GT(exact_with, exact_without);
  EXPECT_GT(exact_with, 0.9 * with.histogram.total());
  EXPECT_EQ(with.histogram.total(), 4 * 199);
}

TEST(Pipeline, NhwcFramesGiveTheSameResult) {
  GameOptions o;
  const Data d = play(o, 2, 40);
  Data t;
  const ref::Dims dims{40, 3, o.height, o.width};
  for (const auto& f : d.frames)
    t.frames.push_back(ref::nchw_to_nhwc(f, dims));
  for (const auto& f : t.frames)
    t.views.push_back({f.data(), 40});
  const auto a = lol::estimate_light_cones({}, 3, o.height, o.width, lol::Layout::nchw, d.views);
  const auto b = lol::estimate_light_cones({}, 3, o.height, o.width, lol::Layout::nhwc, t.views);
  EXPECT_EQ(a.mask, b.mask);
  EXPECT_EQ(a.radius, b.radius);
}

TEST(Pipeline, BadArgumentsThrow) {
  std::vector<float> frames(2 * 3 * 8 * 8, 0.0f);
  lol::PipelineOptions po;
  po.batch = 0;
  EXPECT_THROW(lol::estimate_light_cones(po, 3, 8, 8, lol::Layout::nchw, {{frames.data(), 2}}),
               lol::Error);
  EXPECT_THROW(lol::estimate_light_cones({}, 3, 8, 8, lol::Layout::nchw, {{nullptr, 2}}),
               lol::Error);
  EXPECT_THROW(lol::estimate_light_cones({}, 3, 8, 8, lol::Layout::nchw, {{frames.data(), 0}}),
               lol::Error);
  EXPECT_THROW(lol::estimate_light_cones({}, 0, 8, 8, lol::Layout::nchw, {{frames.data(), 2}}),
               lol::Error);
  // A one-frame episode has no transitions: fine.
  const auto one = lol::estimate_light_cones({}, 3, 8, 8, lol::Layout::nchw, {{frames.data(), 1}});
  EXPECT_TRUE(one.radius[0].empty());
}

}  // namespace
