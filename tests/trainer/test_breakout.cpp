// The mini-Breakout (determinism, value range, locality of the motion measured with lol's
// light-cone radius, multimodal bounces, the paddle following the actions, the HUD score) and the
// report images (PNG files read back, the frame mapping, the violation overlay, the plot).
#include <gtest/gtest.h>
#include <png.h>
#include <lol/light_cone.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "breakout.hpp"
#include "images.hpp"

namespace {

using lol_trainer::BreakoutConfig;
using lol_trainer::Episode;
using lol_trainer::generate_episodes;
using lol_trainer::Image;

// ---- the game's layout at the default size 32 (breakout.cpp's header comment) ----------------

constexpr int kSize = 32;
constexpr int kPlane = kSize * kSize;
constexpr int kHudRows = 7;  // rows 0 .. 6
constexpr int kPaddleY = 28, kPaddleWidth = 6;
constexpr int kSpawnX = 15, kSpawnY = 22;
constexpr int kBricksPerRow = 7, kBrickRows = 3;
constexpr int kBrickLeft = 2, kBrickTop = 10;
const float kBall[3] = {1.0f, 0.2f, -0.6f};
const float kBrickColors[kBrickRows][3] = {
    {0.9f, -0.5f, -0.3f}, {0.9f, 0.6f, -0.4f}, {-0.4f, 0.8f, -0.2f}};

float at(const float* frame, int c, int i, int j) {
  return frame[(c * kSize + i) * kSize + j];
}

bool has_color(const float* frame, int i, int j, const float* color) {
  return at(frame, 0, i, j) == color[0] && at(frame, 1, i, j) == color[1] &&
         at(frame, 2, i, j) == color[2];
}

struct Ball {
  int x = -1, y = -1, pixels = 0;
};

Ball find_ball(const float* frame) {
  Ball ball;
  for (int i = 0; i < kSize; ++i) {
    for (int j = 0; j < kSize; ++j) {
      if (!has_color(frame, i, j, kBall)) continue;
      if (ball.pixels == 0) {
        ball.x = j;
        ball.y = i;
      }
      ball.x = std::min(ball.x, j);
      ++ball.pixels;
    }
  }
  return ball;
}

// The paddle's left column, or -1 when the ball overlaps the paddle's rows (it may cover it).
int find_paddle(const float* frame) {
  const Ball ball = find_ball(frame);
  if (ball.y + 1 >= kPaddleY && ball.y <= kPaddleY + 1) return -1;
  const float white[3] = {1.0f, 1.0f, 1.0f};
  for (int j = 0; j < kSize; ++j) {
    if (has_color(frame, kPaddleY, j, white)) return j;
  }
  return -2;
}

// Bricks still standing: a brick with any pixel of its colour (the 2x2 ball hides at most 4 of 6).
int count_bricks(const float* frame) {
  int alive = 0;
  for (int row = 0; row < kBrickRows; ++row) {
    for (int column = 0; column < kBricksPerRow; ++column) {
      bool any = false;
      for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 3; ++j) {
          any = any || has_color(frame, kBrickTop + 3 * row + i, kBrickLeft + 4 * column + j,
                                 kBrickColors[row]);
        }
      }
      alive += any ? 1 : 0;
    }
  }
  return alive;
}

bool hud_differs(const float* a, const float* b) {
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < kHudRows; ++i) {
      for (int j = 0; j < kSize; ++j) {
        if (at(a, c, i, j) != at(b, c, i, j)) return true;
      }
    }
  }
  return false;
}

bool is_respawn(const float* prev, const float* next) {
  const Ball a = find_ball(prev), b = find_ball(next);
  return std::abs(b.x - a.x) > 2 || std::abs(b.y - a.y) > 2;
}

std::vector<int32_t> radii(const Episode& episode) {
  const int transitions = episode.length - 1;
  std::vector<int32_t> r(static_cast<size_t>(transitions), -1);
  lol::light_cone_radius(lol::Options{}, lol::RadiusOptions{},
                         lol::Shape{transitions, 3, kSize, kSize, lol::Layout::nchw},
                         episode.frame(0, kSize), episode.frame(1, kSize), nullptr, r.data());
  return r;
}

// ---- Breakout ---------------------------------------------------------------------------------

TEST(Breakout, EpisodesHaveLengthFramesAndLengthMinusOneActions) {
  const auto episodes = generate_episodes(BreakoutConfig{}, 3, 50, 11);
  ASSERT_EQ(episodes.size(), 3u);
  for (const Episode& e : episodes) {
    EXPECT_EQ(e.length, 50);
    EXPECT_EQ(e.frames.size(), 50u * 3 * kPlane);
    ASSERT_EQ(e.actions.size(), 49u);
    for (int a : e.actions) {
      EXPECT_GE(a, 0);
      EXPECT_LT(a, lol_trainer::kActions);
    }
  }
  const auto single = generate_episodes(BreakoutConfig{}, 2, 1, 11);
  ASSERT_EQ(single.size(), 2u);
  EXPECT_EQ(single[0].frames.size(), 3u * kPlane);
  EXPECT_TRUE(single[0].actions.empty());
  EXPECT_TRUE(generate_episodes(BreakoutConfig{}, 0, 10, 11).empty());
}

TEST(Breakout, RejectsBadArguments) {
  EXPECT_THROW(generate_episodes(BreakoutConfig{16}, 1, 10, 1), std::invalid_argument);
  EXPECT_THROW(generate_episodes(BreakoutConfig{}, 1, 0, 1), std::invalid_argument);
  EXPECT_THROW(generate_episodes(BreakoutConfig{}, -1, 10, 1), std::invalid_argument);
}

TEST(Breakout, DeterministicInTheSeed) {
  const auto a = generate_episodes(BreakoutConfig{}, 4, 120, 7);
  const auto b = generate_episodes(BreakoutConfig{}, 4, 120, 7);
  const auto c = generate_episodes(BreakoutConfig{}, 4, 120, 8);
  for (size_t e = 0; e < a.size(); ++e) {
    ASSERT_EQ(a[e].frames.size(), b[e].frames.size());
    EXPECT_EQ(std::memcmp(a[e].frames.data(), b[e].frames.data(), a[e].frames.size() * 4), 0);
    EXPECT_EQ(a[e].actions, b[e].actions);
    EXPECT_NE(a[e].frames, c[e].frames);
  }
  // The episodes of one call are different from each other, and episode i does not depend on
  // how many are asked for.
  EXPECT_NE(a[0].frames, a[1].frames);
  const auto fewer = generate_episodes(BreakoutConfig{}, 2, 120, 7);
  EXPECT_EQ(fewer[1].frames, a[1].frames);
  EXPECT_EQ(fewer[1].actions, a[1].actions);
}

TEST(Breakout, ValuesInRangeAndEveryObjectVisibleInEveryChannel) {
  const auto episodes = generate_episodes(BreakoutConfig{}, 4, 200, 3);
  for (const Episode& e : episodes) {
    for (float v : e.frames) {
      ASSERT_TRUE(std::isfinite(v));
      ASSERT_GE(v, -1.0f);
      ASSERT_LE(v, 1.0f);
    }
    for (int t = 0; t < e.length; ++t) {
      EXPECT_EQ(find_ball(e.frame(t, kSize)).pixels, 4) << "t = " << t;
    }
  }
  // Every object differs from the background (-1) in every channel, so each channel's boundary
  // extractor sees it.
  for (int c = 0; c < 3; ++c) {
    EXPECT_NE(kBall[c], -1.0f);
    for (const auto& color : kBrickColors)
      EXPECT_NE(color[c], -1.0f);
  }
  const float* first = episodes[0].frame(0, kSize);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(at(first, c, kPaddleY, 13), 1.0f);  // the paddle starts centred, x = 13
    EXPECT_NE(at(first, c, 1, 1), -1.0f);         // the HUD's first digit, "0"
  }
}

TEST(Breakout, OtherSizesWork) {
  for (int size : {24, 48}) {
    const auto episodes = generate_episodes(BreakoutConfig{size}, 1, 60, 5);
    ASSERT_EQ(episodes[0].frames.size(), 60u * 3 * size * size);
    for (float v : episodes[0].frames) {
      ASSERT_GE(v, -1.0f);
      ASSERT_LE(v, 1.0f);
    }
  }
}

TEST(Breakout, LightConeRadiusIsSmallExceptAtExogenousEvents) {
  const auto episodes = generate_episodes(BreakoutConfig{}, 16, 256, 1);
  int total = 0, local = 0, respawns = 0, restores = 0, hits = 0;
  for (const Episode& e : episodes) {
    const auto r = radii(e);
    for (int t = 0; t + 1 < e.length; ++t) {
      const float* prev = e.frame(t, kSize);
      const float* next = e.frame(t + 1, kSize);
      const int bricks_before = count_bricks(prev), bricks_after = count_bricks(next);
      const bool respawn = is_respawn(prev, next);
      const bool restore = bricks_after > bricks_before;
      respawns += respawn ? 1 : 0;
      restores += restore ? 1 : 0;
      hits += bricks_after != bricks_before ? 1 : 0;
      ++total;
      local += r[static_cast<size_t>(t)] <= 2 ? 1 : 0;
      // Ball, paddle, a vanishing brick and a HUD digit change all stay within 2 px; only the
      // spawn and the restoration of the bricks are non-local.
      if (!respawn && !restore) {
        EXPECT_LE(r[static_cast<size_t>(t)], 2) << "t = " << t;
      }
    }
  }
  const double fraction = static_cast<double>(local) / total;
  RecordProperty("fraction_radius_le_2", std::to_string(fraction));
  EXPECT_GE(fraction, 0.9);  // measured 0.980 (4080 transitions)
  EXPECT_GT(respawns, 0);    // the non-local events do occur ...
  EXPECT_GT(restores, 0);
  EXPECT_GT(hits, 100);  // ... and the paddle keeps the ball in play long enough to hit
  EXPECT_LT(respawns, total / 20);
}

TEST(Breakout, BallMovesAtMostTwoPixelsExceptWhenItRespawns) {
  const auto episodes = generate_episodes(BreakoutConfig{}, 8, 200, 2);
  int respawns = 0;
  for (const Episode& e : episodes) {
    for (int t = 0; t + 1 < e.length; ++t) {
      const Ball a = find_ball(e.frame(t, kSize)), b = find_ball(e.frame(t + 1, kSize));
      if (std::abs(b.x - a.x) > 2 || std::abs(b.y - a.y) > 2) {
        ++respawns;
        EXPECT_EQ(b.x, kSpawnX);
        EXPECT_EQ(b.y, kSpawnY);
        EXPECT_GE(a.y, kPaddleY - 1) << "a respawn only after the ball got past the paddle";
      }
    }
  }
  EXPECT_GT(respawns, 0);
}

TEST(Breakout, NextFrameIsMultimodalFromTheSameState) {
  // Every episode starts from the same frame, but the ball's hidden initial direction is random:
  // the next frame takes several values.
  std::set<std::pair<int, int>> moves;
  std::vector<float> first;
  for (uint32_t seed = 0; seed < 40; ++seed) {
    const auto e = generate_episodes(BreakoutConfig{}, 1, 2, seed)[0];
    const std::vector<float> frame0(e.frames.begin(), e.frames.begin() + 3 * kPlane);
    if (first.empty()) first = frame0;
    EXPECT_EQ(frame0, first) << "seed " << seed;
    const Ball a = find_ball(e.frame(0, kSize)), b = find_ball(e.frame(1, kSize));
    moves.insert({b.x - a.x, b.y - a.y});
  }
  EXPECT_GE(moves.size(), 6u);  // of the 8 (vx, vy) in {-2, -1, 1, 2} x {1, 2}
}

TEST(Breakout, BouncesDrawSeveralDirections) {
  const auto episodes = generate_episodes(BreakoutConfig{}, 16, 256, 4);
  std::set<int> paddle_vx, paddle_vy, wall_speed;
  for (const Episode& e : episodes) {
    for (int t = 1; t + 1 < e.length; ++t) {
      const Ball a = find_ball(e.frame(t - 1, kSize)), b = find_ball(e.frame(t, kSize));
      const Ball c = find_ball(e.frame(t + 1, kSize));
      if (is_respawn(e.frame(t - 1, kSize), e.frame(t, kSize)) ||
          is_respawn(e.frame(t, kSize), e.frame(t + 1, kSize))) {
        continue;
      }
      const bool clear_of_walls = c.x > 0 && c.x < kSize - 2;
      if (b.y == kPaddleY - 2 && a.y <= b.y && c.y < b.y && clear_of_walls) {
        paddle_vx.insert(c.x - b.x);  // bounced on the paddle: the new velocity
        paddle_vy.insert(c.y - b.y);
      }
      if (b.x == 0 && c.x > 0) wall_speed.insert(c.x);  // left from the left wall
    }
  }
  EXPECT_EQ(paddle_vx, (std::set<int>{-2, -1, 1, 2}));
  EXPECT_EQ(paddle_vy, (std::set<int>{-2, -1}));
  EXPECT_EQ(wall_speed, (std::set<int>{1, 2}));
}

TEST(Breakout, ActionsMoveThePaddle) {
  const auto episodes = generate_episodes(BreakoutConfig{}, 8, 200, 5);
  int checked = 0, moved_left = 0, clamped = 0;
  for (const Episode& e : episodes) {
    for (int t = 0; t + 1 < e.length; ++t) {
      const int before = find_paddle(e.frame(t, kSize));
      const int after = find_paddle(e.frame(t + 1, kSize));
      if (before == -1 || after == -1) continue;  // the ball may hide part of the paddle
      ASSERT_GE(before, 0);
      ASSERT_GE(after, 0);
      const int action = e.actions[static_cast<size_t>(t)];
      int expected = before;
      if (action == lol_trainer::kLeft) expected = std::max(before - 2, 0);
      if (action == lol_trainer::kRight) expected = std::min(before + 2, kSize - kPaddleWidth);
      EXPECT_EQ(after, expected) << "t = " << t << ", action " << action;
      ++checked;
      moved_left += action == lol_trainer::kLeft && after < before ? 1 : 0;
      clamped += action != lol_trainer::kStay && after == before ? 1 : 0;
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(moved_left, 50);
  EXPECT_GT(clamped, 0);  // the walls are reached and stop the paddle
}

TEST(Breakout, ScoreDigitsChangeExactlyWhenABrickIsHit) {
  const auto episodes = generate_episodes(BreakoutConfig{}, 8, 256, 6);
  int hits = 0;
  for (const Episode& e : episodes) {
    for (int t = 0; t + 1 < e.length; ++t) {
      const float* prev = e.frame(t, kSize);
      const float* next = e.frame(t + 1, kSize);
      const bool hit = count_bricks(next) != count_bricks(prev);
      EXPECT_EQ(hud_differs(prev, next), hit) << "t = " << t;
      hits += hit ? 1 : 0;
    }
  }
  EXPECT_GT(hits, 50);
}

// ---- Images -----------------------------------------------------------------------------------

std::string temp_path(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(testing::TempDir()) / "lol_trainer_images_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

std::vector<unsigned char> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}

uint32_t big_endian(const std::vector<unsigned char>& bytes, size_t at) {
  return (uint32_t{bytes[at]} << 24) | (uint32_t{bytes[at + 1]} << 16) |
         (uint32_t{bytes[at + 2]} << 8) | uint32_t{bytes[at + 3]};
}

// The PNG signature and the IHDR chunk's width and height.
void expect_png(const std::string& path, uint32_t width, uint32_t height) {
  const auto bytes = read_bytes(path);
  ASSERT_GE(bytes.size(), 33u) << path;
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  EXPECT_EQ(std::memcmp(bytes.data(), signature, 8), 0);
  EXPECT_EQ(big_endian(bytes, 8), 13u);
  EXPECT_EQ(std::memcmp(bytes.data() + 12, "IHDR", 4), 0);
  EXPECT_EQ(big_endian(bytes, 16), width);
  EXPECT_EQ(big_endian(bytes, 20), height);
}

const unsigned char* pixel(const Image& image, int x, int y) {
  return &image.rgb[(static_cast<size_t>(y) * image.width + x) * 3];
}

void expect_pixel(const Image& image, int x, int y, int r, int g, int b) {
  const unsigned char* p = pixel(image, x, y);
  EXPECT_EQ(p[0], r) << "(" << x << ", " << y << ")";
  EXPECT_EQ(p[1], g) << "(" << x << ", " << y << ")";
  EXPECT_EQ(p[2], b) << "(" << x << ", " << y << ")";
}

TEST(Images, WritePngWritesAValidPngThatReadsBack) {
  Image image;
  image.width = 5;
  image.height = 3;
  for (int i = 0; i < image.width * image.height * 3; ++i) {
    image.rgb.push_back(static_cast<unsigned char>(i * 17));
  }
  const std::string path = temp_path("pattern.png");
  lol_trainer::write_png(path, image);
  expect_png(path, 5, 3);
  EXPECT_EQ(read_bytes(path)[24], 8);  // bit depth
  EXPECT_EQ(read_bytes(path)[25], 2);  // colour type RGB

  png_image back;
  std::memset(&back, 0, sizeof(back));
  back.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&back, path.c_str())) << back.message;
  back.format = PNG_FORMAT_RGB;
  std::vector<unsigned char> rgb(PNG_IMAGE_SIZE(back));
  ASSERT_TRUE(png_image_finish_read(&back, nullptr, rgb.data(), 0, nullptr)) << back.message;
  EXPECT_EQ(back.width, 5u);
  EXPECT_EQ(back.height, 3u);
  EXPECT_EQ(rgb, image.rgb);
}

TEST(Images, WritePngThrowsNamingThePath) {
  Image image;
  image.width = 2;
  image.height = 2;
  image.rgb.assign(12, 100);
  const std::string impossible = "/nonexistent/dir/x.png";
  try {
    lol_trainer::write_png(impossible, image);
    FAIL() << "no exception";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(impossible), std::string::npos) << error.what();
  }
  Image broken = image;
  broken.rgb.resize(11);
  EXPECT_THROW(lol_trainer::write_png(temp_path("broken.png"), broken), std::runtime_error);
  EXPECT_THROW(lol_trainer::write_png(temp_path("empty.png"), Image{}), std::runtime_error);
}

TEST(Images, FrameImageMapsTheRangeAndScales) {
  // A 2x2 frame: channel 0 = {-1, 1, 0, 2}, channel 1 = {-3, -1, -1, -1}, channel 2 = 1.
  const float frame[12] = {-1.0f, 1.0f,  0.0f, 2.0f, -3.0f, -1.0f,
                           -1.0f, -1.0f, 1.0f, 1.0f, 1.0f,  1.0f};
  const Image image = lol_trainer::frame_image(frame, 2, 3);
  ASSERT_EQ(image.width, 6);
  ASSERT_EQ(image.height, 6);
  ASSERT_EQ(image.rgb.size(), 6u * 6 * 3);
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 6; ++x) {
      const int source = (y / 3) * 2 + x / 3;
      const int expected_r[4] = {0, 255, 128, 255};
      expect_pixel(image, x, y, expected_r[source], 0, 255);
    }
  }
}

TEST(Images, ViolationPairHasTheSizeAndTheOverlays) {
  constexpr int size = 4, scale = 2;
  std::vector<float> left(3 * size * size, -1.0f), right(3 * size * size, -1.0f);
  left[0] = 1.0f;  // channel 0 of the left frame's pixel (0, 0)
  std::vector<unsigned char> emerged(size * size, 0), vanished(size * size, 0);
  emerged[1 * size + 2] = 1;   // row 1, column 2
  vanished[3 * size + 0] = 1;  // row 3, column 0
  const Image pair =
      lol_trainer::violation_pair(left.data(), right.data(), size, emerged, vanished, scale);
  const int gap = 4;
  ASSERT_EQ(pair.width, 2 * size * scale + gap);
  ASSERT_EQ(pair.height, size * scale);
  const int right_x = size * scale + gap;
  // 60 % overlay over black: 0.6 * 255 = 153.
  for (int dy = 0; dy < scale; ++dy) {
    for (int dx = 0; dx < scale; ++dx) {
      expect_pixel(pair, right_x + 2 * scale + dx, 1 * scale + dy, 153, 0, 0);  // red
      expect_pixel(pair, right_x + 0 * scale + dx, 3 * scale + dy, 0, 0, 153);  // blue
      expect_pixel(pair, dx, dy, 255, 0, 0);                                    // left untouched
    }
  }
  expect_pixel(pair, right_x, 0, 0, 0, 0);  // unflagged pixels keep the frame
  expect_pixel(pair, 0, 3 * scale, 0, 0, 0);
  for (int x = size * scale; x < right_x; ++x) {  // the gap is light
    EXPECT_GE(pixel(pair, x, 0)[0], 128);
  }
  EXPECT_THROW(lol_trainer::violation_pair(left.data(), right.data(), size,
                                           std::vector<unsigned char>(3), vanished, scale),
               std::invalid_argument);
}

TEST(Images, StackPlacesImagesTopToBottomWithAGap) {
  Image a, b;
  a.width = 3;
  a.height = 2;
  a.rgb.assign(3 * 2 * 3, 10);
  b.width = 5;
  b.height = 1;
  b.rgb.assign(5 * 1 * 3, 20);
  const Image s = lol_trainer::stack({a, b}, 2);
  ASSERT_EQ(s.width, 5);
  ASSERT_EQ(s.height, 2 + 2 + 1);
  EXPECT_EQ(pixel(s, 0, 0)[0], 10);
  EXPECT_EQ(pixel(s, 2, 1)[0], 10);
  EXPECT_EQ(pixel(s, 4, 4)[0], 20);
  EXPECT_EQ(pixel(s, 0, 4)[0], 20);
  EXPECT_NE(pixel(s, 0, 2)[0], 10);  // the gap
  EXPECT_NE(pixel(s, 0, 2)[0], 20);
  EXPECT_EQ(lol_trainer::stack({}, 2).rgb.size(), 0u);
}

TEST(Images, WriteHausdorffPlotWritesAPng) {
  std::vector<lol_trainer::Series> series(2);
  series[0].label = "lambda = 0";
  series[1].label = "lambda = 0.01 #1";
  for (int k = 1; k <= 15; ++k) {
    series[0].mean.push_back(1.0 + 0.3 * k);
    series[0].spread.push_back(0.2 + 0.02 * k);
    series[1].mean.push_back(1.0 + 0.1 * k);
    series[1].spread.push_back(0.1);
  }
  // Twice: PLplot's global state is left clean for the next plot.
  for (const char* name : {"hausdorff.png", "hausdorff_again.png"}) {
    const std::string path = temp_path(name);
    std::remove(path.c_str());
    lol_trainer::write_hausdorff_plot(path, series, "Hausdorff distance vs horizon");
    ASSERT_TRUE(std::filesystem::exists(path));
    EXPECT_GT(std::filesystem::file_size(path), 1000u);
    expect_png(path, 960, 640);
  }
  EXPECT_THROW(lol_trainer::write_hausdorff_plot("/nonexistent/dir/plot.png", series, "t"),
               std::runtime_error);
  auto bad = series;
  bad[1].spread.pop_back();
  EXPECT_THROW(lol_trainer::write_hausdorff_plot(temp_path("bad.png"), bad, "t"),
               std::invalid_argument);
}

}  // namespace
