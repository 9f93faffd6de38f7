// The estimator pipeline as a trainer runs it before training: episodes of a synthetic game
// (sprites moving 2 pixels a step under a HUD with a score counter and a blinking indicator) ->
// the static mask, r_t for every transition, the dataset radius. Prints what it found.
#include <lol/lol.hpp>

#include <cstdio>
#include <vector>

#include "synthetic_game.hpp"

int main() {
  using lol_examples::GameOptions;
  using lol_examples::SyntheticGame;
  const int64_t episodes = 4, steps = 200;
  std::vector<std::vector<float>> frames;
  std::vector<lol::EpisodeView> views;
  GameOptions game_options;
  for (int64_t e = 0; e < episodes; ++e) {
    game_options.seed = static_cast<uint32_t>(100 + e);
    SyntheticGame game(game_options);
    frames.push_back(game.episode(steps));
    views.push_back({frames.back().data(), steps});
  }
  lol::PipelineOptions options;
  const lol::LightCones cones =
      lol::estimate_light_cones(options, SyntheticGame::kChannels, game_options.height,
                                game_options.width, lol::Layout::nchw, views);

  std::printf("%lld episodes x %lld frames of (3, %lld, %lld); sprites move %d px a step\n",
              static_cast<long long>(episodes), static_cast<long long>(steps),
              static_cast<long long>(game_options.height),
              static_cast<long long>(game_options.width), game_options.max_speed);
  std::printf("static mask estimated at r_ref = %d\n", cones.reference_radius);
  std::printf("dataset radius (q = %.2f of r_t) = %d\n", options.dataset_quantile,
              cones.dataset_radius);
  std::printf("r_t histogram:");
  for (const auto& [r, n] : cones.histogram.bins()) {
    std::printf(" r=%d: %lld", r, static_cast<long long>(n));
  }
  std::printf("\nthe mask, one character per 2x2 pixels (' ' M = 1, '.' > 0.5, '#' <= 0.5):\n");
  const int64_t w = game_options.width;
  for (int64_t i = 0; i < game_options.height; i += 2) {
    std::printf("  ");
    for (int64_t j = 0; j < w; j += 2) {
      float m = 1.0f;
      for (int64_t di = 0; di < 2; ++di)
        for (int64_t dj = 0; dj < 2; ++dj)
          m = std::min(m, cones.mask[static_cast<size_t>((i + di) * w + j + dj)]);
      std::putchar(m >= 1.0f ? ' ' : (m > 0.5f ? '.' : '#'));
    }
    std::printf("|\n");
  }
  return 0;
}
