// A deterministic mini-Breakout: the reference trainer's test bed (see breakout.hpp).
//
// The field is (3, size, size), size >= 24 (32 by default), row 0 at the top; background -1.
//   HUD      rows 0 .. 6: the score (mod 100) as two 3x5 digits, colour (0.2, 0.6, 1.0), at
//            rows 1 .. 5, columns 1 .. 3 and 5 .. 7. The boundary of the digits (a 3x3 gradient
//            operator) stays inside rows 0 .. 6, columns 0 .. 8. Nothing else is ever drawn there.
//   ball     2x2 px, colour (1, 0.2, -0.6); top-left (x, y) with 0 <= x <= size - 2 and
//            y >= kPlayTop = 8 (so its boundary starts at row 7), velocity |vx|, |vy| in {1, 2}.
//   bricks   3 rows of 3x2 px bricks with 1 px gaps at rows 10-11, 13-14, 16-17; (size - 2) / 4
//            bricks per row, centred (7 at columns 2 + 4k .. 4 + 4k for size 32). Row colours
//            (0.9, -0.5, -0.3), (0.9, 0.6, -0.4), (-0.4, 0.8, -0.2).
//   paddle   6x2 px at rows size - 4 .. size - 3, colour (1, 1, 1), x in [0, size - 6].
//
// One step, given the action: the paddle moves by 2 px (left / stay / right, clamped); the ball
// moves by (vx, vy), then
//   - side wall (the ball would leave [0, size - 2]): clamped to the wall, vx reflected with a
//     random new magnitude in {1, 2};
//   - top wall (y < kPlayTop): clamped, vy reflected, new vx drawn from {-2, -1, 1, 2};
//   - a brick overlapping the ball's new position: the brick vanishes, the score grows by one, vy
//     is reflected (the ball stays where the brick was). The ball overlaps at most one brick;
//   - the paddle, crossed from above while overlapping it horizontally: the ball is put on top of
//     it, new vx from {-2, -1, 1, 2} and new vy from {-1, -2};
//   - the bottom (the ball would leave the frame): the ball respawns at (size/2 - 1, spawn row)
//     with vx from {-2, -1, 1, 2} and vy from {1, 2} (a non-local "spawn").
// When the last brick goes, every brick is restored in the same step. Everything moves by at most
// 2 px per step except the vanishing bricks, the HUD, respawns and restorations.
//
// Every episode starts from the same frame (full bricks, score 00, the ball at the spawn point,
// the paddle centred) with a random hidden initial velocity, so even frame 1 given frame 0 is
// multimodal. Randomness: one std::mt19937 per episode, seeded from (seed, episode index) only
// (episode i is the same whatever `count` is), drawn only through std::uniform_int_distribution,
// one draw per statement.
#include "breakout.hpp"

#include <algorithm>
#include <random>
#include <stdexcept>
#include <string>

namespace lol_trainer {
namespace {

constexpr int kMinSize = 24;
constexpr int kPlayTop = 8;      // the ball's smallest y (its top row)
constexpr int kBall = 2;         // the ball is kBall x kBall
constexpr int kPaddleWidth = 6;  // the paddle is kPaddleWidth x kPaddleHeight
constexpr int kPaddleHeight = 2;
constexpr int kPaddleStep = 2;
constexpr int kBrickRows = 3;
constexpr int kBrickTop = 10;  // the first brick row's top
constexpr int kBrickWidth = 3;
constexpr int kBrickHeight = 2;
constexpr int kBrickPitch = 4;     // horizontally: 3 px brick + 1 px gap
constexpr int kBrickRowPitch = 3;  // vertically: 2 px brick + 1 px gap
constexpr int kDigitWidth = 3;
constexpr int kDigitHeight = 5;
constexpr int kHudTop = 1;
constexpr int kHudLeft = 1;
constexpr int kFollowPercent = 80;  // the policy follows the ball with this probability

struct Color {
  float c[kFrameChannels];
};
constexpr Color kBallColor = {{1.0f, 0.2f, -0.6f}};
constexpr Color kPaddleColor = {{1.0f, 1.0f, 1.0f}};
constexpr Color kHudColor = {{0.2f, 0.6f, 1.0f}};
constexpr Color kBrickColors[kBrickRows] = {
    {{0.9f, -0.5f, -0.3f}}, {{0.9f, 0.6f, -0.4f}}, {{-0.4f, 0.8f, -0.2f}}};
constexpr float kBackground = -1.0f;

// 3x5 digits, one string of 15 characters per digit, row-major.
constexpr const char* kDigits[10] = {
    "###"
    "#.#"
    "#.#"
    "#.#"
    "###",
    ".#."
    "##."
    ".#."
    ".#."
    "###",
    "###"
    "..#"
    "###"
    "#.."
    "###",
    "###"
    "..#"
    "###"
    "..#"
    "###",
    "#.#"
    "#.#"
    "###"
    "..#"
    "..#",
    "###"
    "#.."
    "###"
    "..#"
    "###",
    "###"
    "#.."
    "###"
    "#.#"
    "###",
    "###"
    "..#"
    "..#"
    "..#"
    "..#",
    "###"
    "#.#"
    "###"
    "#.#"
    "###",
    "###"
    "#.#"
    "###"
    "..#"
    "###"};

// The geometry, derived from the size.
struct Layout {
  int size = 0;
  int bricks_per_row = 0;
  int brick_left = 0;  // the first brick's left column
  int paddle_y = 0;    // the paddle's top row
  int spawn_x = 0, spawn_y = 0;

  explicit Layout(int frame_size) : size(frame_size) {
    bricks_per_row = (size - 2) / kBrickPitch;
    brick_left = (size - (bricks_per_row * kBrickPitch - 1)) / 2;
    paddle_y = size - 4;
    const int below_bricks = kBrickTop + kBrickRows * kBrickRowPitch;  // first free row
    spawn_y = (below_bricks + paddle_y - kBall) / 2;
    spawn_x = size / 2 - 1;
  }
  int brick_x(int column) const { return brick_left + column * kBrickPitch; }
  int brick_y(int row) const { return kBrickTop + row * kBrickRowPitch; }
  int brick_count() const { return kBrickRows * bricks_per_row; }
};

uint32_t episode_seed(uint32_t seed, int episode) {
  // splitmix64 of (seed, episode): independent-looking streams, fixed by the two numbers only.
  uint64_t z = (static_cast<uint64_t>(seed) << 32) ^ static_cast<uint64_t>(episode);
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<uint32_t>(z ^ (z >> 32));
}

int draw(std::mt19937& rng, int lo, int hi) {
  std::uniform_int_distribution<int> distribution(lo, hi);
  return distribution(rng);
}

// A velocity component from {-2, -1, 1, 2}.
int draw_signed(std::mt19937& rng) {
  constexpr int kOptions[4] = {-2, -1, 1, 2};
  return kOptions[draw(rng, 0, 3)];
}

bool overlaps(int ax, int ay, int aw, int ah, int bx, int by, int bw, int bh) {
  return ax < bx + bw && bx < ax + aw && ay < by + bh && by < ay + ah;
}

class Game {
 public:
  Game(const Layout& layout, std::mt19937& rng)
      : layout_(layout), rng_(rng), bricks_(static_cast<size_t>(layout.brick_count()), 1) {
    paddle_x_ = (layout_.size - kPaddleWidth) / 2;
    respawn();
  }

  // The noisy policy: mostly toward the ball, otherwise uniform.
  int policy() {
    const int follow = draw(rng_, 0, 99);
    if (follow >= kFollowPercent) return draw(rng_, 0, kActions - 1);
    const int ball_center2 = 2 * ball_x_ + kBall;  // doubled centres: integers
    const int paddle_center2 = 2 * paddle_x_ + kPaddleWidth;
    if (ball_center2 < paddle_center2 - 2) return kLeft;
    if (ball_center2 > paddle_center2 + 2) return kRight;
    return kStay;
  }

  void step(int action) {
    if (action == kLeft) paddle_x_ -= kPaddleStep;
    if (action == kRight) paddle_x_ += kPaddleStep;
    paddle_x_ = std::clamp(paddle_x_, 0, layout_.size - kPaddleWidth);

    int nx = ball_x_ + vx_;
    int ny = ball_y_ + vy_;
    if (nx < 0 || nx > layout_.size - kBall) {  // side walls
      nx = std::clamp(nx, 0, layout_.size - kBall);
      const int magnitude = draw(rng_, 1, 2);
      vx_ = nx == 0 ? magnitude : -magnitude;
    }
    if (ny < kPlayTop) {  // top wall
      ny = kPlayTop;
      vy_ = -vy_;
      vx_ = draw_signed(rng_);
    }
    if (hit_brick(nx, ny)) {
      vy_ = -vy_;
    } else if (vy_ > 0 && ball_y_ + kBall <= layout_.paddle_y && ny + kBall > layout_.paddle_y &&
               nx < paddle_x_ + kPaddleWidth && paddle_x_ < nx + kBall) {
      // the paddle, crossed from above
      ny = layout_.paddle_y - kBall;
      vx_ = draw_signed(rng_);
      vy_ = -draw(rng_, 1, 2);
    }
    if (ny > layout_.size - kBall) {  // lost below the paddle
      respawn();
      return;
    }
    ball_x_ = nx;
    ball_y_ = ny;
  }

  void render(float* frame) const {
    const int size = layout_.size;
    std::fill(frame, frame + static_cast<size_t>(kFrameChannels) * size * size, kBackground);
    for (int row = 0; row < kBrickRows; ++row) {
      for (int column = 0; column < layout_.bricks_per_row; ++column) {
        if (bricks_[static_cast<size_t>(row * layout_.bricks_per_row + column)]) {
          fill(frame, layout_.brick_x(column), layout_.brick_y(row), kBrickWidth, kBrickHeight,
               kBrickColors[row]);
        }
      }
    }
    fill(frame, paddle_x_, layout_.paddle_y, kPaddleWidth, kPaddleHeight, kPaddleColor);
    fill(frame, ball_x_, ball_y_, kBall, kBall, kBallColor);
    const int shown = score_ % 100;
    draw_digit(frame, shown / 10, kHudLeft, kHudTop);
    draw_digit(frame, shown % 10, kHudLeft + kDigitWidth + 1, kHudTop);
  }

 private:
  void respawn() {
    ball_x_ = layout_.spawn_x;
    ball_y_ = layout_.spawn_y;
    vx_ = draw_signed(rng_);
    vy_ = draw(rng_, 1, 2);
  }

  // Removes the brick overlapping a ball at (x, y), if any (at most one: the gaps are 1 px and the
  // ball 2 px wide and tall), counts it and restores every brick when it was the last one.
  bool hit_brick(int x, int y) {
    for (int row = 0; row < kBrickRows; ++row) {
      for (int column = 0; column < layout_.bricks_per_row; ++column) {
        unsigned char& alive = bricks_[static_cast<size_t>(row * layout_.bricks_per_row + column)];
        if (alive && overlaps(x, y, kBall, kBall, layout_.brick_x(column), layout_.brick_y(row),
                              kBrickWidth, kBrickHeight)) {
          alive = 0;
          ++score_;
          if (--alive_count_ == 0) {
            std::fill(bricks_.begin(), bricks_.end(), 1);
            alive_count_ = layout_.brick_count();
          }
          return true;
        }
      }
    }
    return false;
  }

  void fill(float* frame, int x, int y, int width, int height, const Color& color) const {
    const int size = layout_.size;
    for (int c = 0; c < kFrameChannels; ++c) {
      for (int i = std::max(y, 0); i < std::min(y + height, size); ++i) {
        for (int j = std::max(x, 0); j < std::min(x + width, size); ++j) {
          frame[(static_cast<size_t>(c) * size + i) * size + j] = color.c[c];
        }
      }
    }
  }

  void draw_digit(float* frame, int digit, int x, int y) const {
    const char* glyph = kDigits[digit];
    for (int i = 0; i < kDigitHeight; ++i) {
      for (int j = 0; j < kDigitWidth; ++j) {
        if (glyph[i * kDigitWidth + j] == '#') fill(frame, x + j, y + i, 1, 1, kHudColor);
      }
    }
  }

  Layout layout_;
  std::mt19937& rng_;
  std::vector<unsigned char> bricks_;  // row-major, 1 = alive
  int alive_count_ = layout_.brick_count();
  int score_ = 0;
  int paddle_x_ = 0;
  int ball_x_ = 0, ball_y_ = 0, vx_ = 1, vy_ = 1;
};

}  // namespace

std::vector<Episode> generate_episodes(const BreakoutConfig& config, int count, int length,
                                       uint32_t seed) {
  if (config.size < kMinSize) {
    throw std::invalid_argument("generate_episodes: size must be >= " + std::to_string(kMinSize) +
                                ", got " + std::to_string(config.size));
  }
  if (count < 0 || length < 1) {
    throw std::invalid_argument("generate_episodes: need count >= 0 and length >= 1, got " +
                                std::to_string(count) + " and " + std::to_string(length));
  }
  const Layout layout(config.size);
  const size_t frame_elements = static_cast<size_t>(kFrameChannels) * config.size * config.size;
  std::vector<Episode> episodes(static_cast<size_t>(count));
  for (int e = 0; e < count; ++e) {
    std::mt19937 rng(episode_seed(seed, e));
    Game game(layout, rng);
    Episode& episode = episodes[static_cast<size_t>(e)];
    episode.length = length;
    episode.frames.resize(frame_elements * static_cast<size_t>(length));
    episode.actions.reserve(static_cast<size_t>(length - 1));
    game.render(episode.frames.data());
    for (int t = 1; t < length; ++t) {
      const int action = game.policy();
      episode.actions.push_back(action);
      game.step(action);
      game.render(episode.frames.data() + frame_elements * static_cast<size_t>(t));
    }
  }
  return episodes;
}

}  // namespace lol_trainer
