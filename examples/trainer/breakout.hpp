// A deterministic mini-Breakout for the reference trainer (see breakout.cpp): 32x32 RGB frames in
// [-1, 1], an action-controlled paddle, a ball whose direction after a bounce is drawn from a few
// options (so the next frame is genuinely multimodal), bricks, and a HUD score counter.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lol_trainer {

enum Action : int { kLeft = 0, kStay = 1, kRight = 2 };
inline constexpr int kActions = 3;
inline constexpr int kFrameChannels = 3;

struct BreakoutConfig {
  int size = 32;  // frames are (3, size, size)
};

// One recorded episode: frames[t] is (3, size, size) NCHW, t = 0 .. length - 1; actions[t] is the
// action taken at frame t that led to frame t + 1 (length - 1 entries).
struct Episode {
  int length = 0;
  std::vector<float> frames;
  std::vector<int> actions;
  const float* frame(int t, int size) const {
    return frames.data() + static_cast<size_t>(t) * kFrameChannels * size * size;
  }
};

// `count` episodes of `length` frames, deterministic in `seed`, played by a noisy policy that
// mostly follows the ball.
std::vector<Episode> generate_episodes(const BreakoutConfig& config, int count, int length,
                                       uint32_t seed);

}  // namespace lol_trainer
