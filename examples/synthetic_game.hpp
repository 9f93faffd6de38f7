// A small synthetic game for lol's estimator example and tests, deterministic per seed: sprites
// that move by a known number of pixels per step in a play field and bounce off its walls, and a
// HUD above it with a score counter (a seven-segment number that changes every few steps) and a
// blinking indicator: the exogenous, non-local changes the static mask is for.
// Frames are (3, H, W) float32 in [-1, 1], NCHW, one after the other.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

namespace lol_examples {

struct GameOptions {
  int64_t height = 56, width = 56;
  int64_t hud_rows = 20;  // rows [0, hud_rows) are the HUD, the rest the play field
  int sprites = 6;        // at most 7
  int max_speed = 2;      // every sprite moves by exactly this many pixels (Chebyshev) a step
  int score_period = 12;  // the score goes up (by 7) every this many steps
  int blink_period = 24;  // the indicator is on for half of every period
  bool hud = true;        // false: no score, no indicator (the HUD rows stay empty)
  uint32_t seed = 1;
};

struct Rect {
  int64_t top, left, height, width;
  bool contains(int64_t i, int64_t j) const {
    return i >= top && i < top + height && j >= left && j < left + width;
  }
};

class SyntheticGame {
 public:
  static constexpr int64_t kChannels = 3;

  explicit SyntheticGame(const GameOptions& options) : o_(options), rng_(options.seed) {
    std::uniform_int_distribution<int> size(5, 9), speed(-o_.max_speed, o_.max_speed);
    const int64_t color_offset = static_cast<int64_t>(rng_() % 7);
    for (int s = 0; s < o_.sprites; ++s) {
      Sprite sp;
      sp.h = size(rng_);
      sp.w = size(rng_);
      std::uniform_int_distribution<int64_t> row(o_.hud_rows + 1, o_.height - sp.h - 1);
      std::uniform_int_distribution<int64_t> col(1, o_.width - sp.w - 1);
      sp.i = row(rng_);
      sp.j = col(rng_);
      // Exactly max_speed along at least one axis, so every step moves by max_speed.
      sp.vi = speed(rng_);
      sp.vj = (rng_() & 1) ? o_.max_speed : -o_.max_speed;
      if (rng_() & 1) std::swap(sp.vi, sp.vj);
      // Per channel, every sprite has its own level (7 levels 0.2 apart): two sprites that touch
      // still have a boundary between them in every channel, so when they part, the boundary
      // that appears has a source within the step.
      for (int64_t c = 0; c < kChannels; ++c) {
        sp.color[c] = -0.2f + 0.2f * static_cast<float>((s + 2 * c + color_offset) % 7);
      }
      sprites_.push_back(sp);
    }
  }

  // The HUD's two regions, for tests.
  Rect score_region() const { return {1, 2, 18, 38}; }
  Rect indicator_region() const { return {5, o_.width - 12, 8, 8}; }
  Rect play_field() const { return {o_.hud_rows, 0, o_.height - o_.hud_rows, o_.width}; }

  int64_t frame_size() const { return kChannels * o_.height * o_.width; }

  // Draws the current frame into out (frame_size() floats), then advances one step.
  void step(float* out) {
    draw(out);
    ++t_;
    for (Sprite& s : sprites_) {
      // Bounce: reverse an axis whose move would leave the play field.
      if (s.i + s.vi < o_.hud_rows + 1 || s.i + s.h + s.vi > o_.height - 1) s.vi = -s.vi;
      if (s.j + s.vj < 1 || s.j + s.w + s.vj > o_.width - 1) s.vj = -s.vj;
      s.i += s.vi;
      s.j += s.vj;
    }
  }

  // An episode of `steps` frames, one after the other.
  std::vector<float> episode(int64_t steps) {
    std::vector<float> frames(static_cast<size_t>(steps * frame_size()));
    for (int64_t t = 0; t < steps; ++t)
      step(frames.data() + t * frame_size());
    return frames;
  }

 private:
  struct Sprite {
    int64_t i = 0, j = 0, h = 0, w = 0;
    int vi = 0, vj = 0;
    float color[kChannels] = {0, 0, 0};
  };

  void fill(float* out, const Rect& r, const float* color) const {
    const int64_t plane = o_.height * o_.width;
    for (int64_t i = r.top; i < r.top + r.height; ++i)
      for (int64_t j = r.left; j < r.left + r.width; ++j)
        if (i >= 0 && i < o_.height && j >= 0 && j < o_.width)
          for (int64_t c = 0; c < kChannels; ++c)
            out[c * plane + i * o_.width + j] = color[c];
  }

  // A digit as dice-like dots: a 3 x 3 grid of 2 x 2 dots at a pitch of 7 pixels, each value a
  // different pattern. A dot that lights up lies farther than the sprites' speed from every other
  // dot's boundary: a HUD change the light cone cannot explain, as in real games' score fonts.
  void digit(float* out, int value, int64_t top, int64_t left) const {
    static const int dots[10] = {0x0aa, 0x010, 0x101, 0x111, 0x145,
                                 0x155, 0x16d, 0x17d, 0x1ef, 0x1ff};
    const float white[kChannels] = {1.0f, 1.0f, 1.0f};
    for (int k = 0; k < 9; ++k) {
      if (dots[value] & (1 << k)) fill(out, {top + 7 * (k / 3), left + 7 * (k % 3), 2, 2}, white);
    }
  }

  void draw(float* out) const {
    for (int64_t k = 0; k < frame_size(); ++k)
      out[k] = -1.0f;
    for (const Sprite& sp : sprites_)
      fill(out, {sp.i, sp.j, sp.h, sp.w}, sp.color);
    if (!o_.hud) return;
    const int score = static_cast<int>((7 * (t_ / o_.score_period)) % 100);
    const Rect s = score_region();
    digit(out, score / 10, s.top + 1, s.left + 1);
    digit(out, score % 10, s.top + 1, s.left + 21);
    if ((t_ % o_.blink_period) < o_.blink_period / 2) {
      const Rect r = indicator_region();
      const float amber[kChannels] = {1.0f, 0.6f, -0.6f};
      fill(out, {r.top + 1, r.left + 1, r.height - 2, r.width - 2}, amber);
    }
  }

  GameOptions o_;
  std::mt19937 rng_;
  std::vector<Sprite> sprites_;
  int64_t t_ = 0;
};

}  // namespace lol_examples
