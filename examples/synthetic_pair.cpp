// lol's main job until the reference trainer lands: the locality loss and its gradient on a
// synthetic pair of frames, printed. A batch of four transitions of one 3 x 64 x 64 frame of
// sprites: the sprites move by 1 pixel (inside the light cone r = 2), by 6 (outside), the
// pixel average of the two (the blur an L2 model predicts), and the frame noised at sigma = 0.5
// (gated to half weight).
#include <lol/lol.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace {

constexpr int64_t kChannels = 3, kHeight = 64, kWidth = 64;
constexpr int64_t kPlane = kHeight * kWidth, kFrame = kChannels * kPlane;

struct Sprite {
  int64_t top, left, size;
  float color[kChannels];
};

void draw(const std::vector<Sprite>& sprites, int64_t shift, float* frame) {
  for (int64_t p = 0; p < kFrame; ++p)
    frame[p] = -1.0f;
  for (const Sprite& s : sprites) {
    for (int64_t c = 0; c < kChannels; ++c) {
      for (int64_t i = s.top; i < s.top + s.size && i < kHeight; ++i) {
        for (int64_t j = s.left + shift; j < s.left + shift + s.size && j < kWidth; ++j) {
          frame[c * kPlane + i * kWidth + j] = s.color[c];
        }
      }
    }
  }
}

}  // namespace

int main() {
  const std::vector<Sprite> sprites = {{8, 6, 10, {1.0f, -0.2f, 0.4f}},
                                       {30, 20, 7, {0.3f, 1.0f, -0.6f}},
                                       {44, 4, 12, {1.0f, 1.0f, 1.0f}}};
  const int64_t batch = 4;
  std::vector<float> prev(batch * kFrame), pred(batch * kFrame), grad(batch * kFrame);
  std::vector<float> step1(kFrame), step6(kFrame);
  draw(sprites, 1, step1.data());
  draw(sprites, 6, step6.data());
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.05f);
  for (int64_t b = 0; b < batch; ++b)
    draw(sprites, 0, prev.data() + b * kFrame);
  for (int64_t p = 0; p < kFrame; ++p) {
    pred[p] = step1[p];
    pred[kFrame + p] = step6[p];
    pred[2 * kFrame + p] = 0.5f * (step1[p] + step6[p]);
    pred[3 * kFrame + p] = step1[p] + noise(rng);
  }
  const char* names[] = {"moved by 1 (inside r = 2)", "moved by 6 (outside)",
                         "average of the two (blur)", "moved by 1 + noise, sigma 0.5"};
  const std::vector<int32_t> radius(batch, 2);
  const std::vector<float> sigma = {0.0f, 0.0f, 0.0f, 0.5f};

  lol::Options options;  // DESIGN.md's defaults: Sobel, t = 0.05, kappa = 1, lambda = 0.01, mean
  const lol::Shape shape{batch, kChannels, kHeight, kWidth, lol::Layout::nchw};
  std::vector<float> emerge(batch), vanish(batch);
  lol::LossInputs in;
  in.pred = pred.data();
  in.prev = prev.data();
  in.radius = radius.data();
  in.sigma = sigma.data();
  lol::LossOutputs out;
  out.emerge = emerge.data();
  out.vanish = vanish.data();
  out.grad_pred = grad.data();
  const float loss = lol::loss(options, shape, in, out);

  std::printf("lol %s, SIMD target %s\n", lol::version_string(), lol::simd_target());
  std::printf("batch (%lld, %lld, %lld, %lld), r = 2, lambda = %g, kappa = %g\n",
              static_cast<long long>(batch), static_cast<long long>(kChannels),
              static_cast<long long>(kHeight), static_cast<long long>(kWidth), options.lambda,
              options.cone_sharpness);
  std::printf("%-32s %12s %12s %14s\n", "prediction", "emerge", "vanish", "|dL/dpred|_1");
  for (int64_t b = 0; b < batch; ++b) {
    double norm = 0.0;
    for (int64_t p = 0; p < kFrame; ++p)
      norm += std::fabs(grad[b * kFrame + p]);
    std::printf("%-32s %12.6f %12.6f %14.6e\n", names[b], emerge[b], vanish[b], norm);
  }
  std::printf("L = %.9g\n", loss);
  return 0;
}
