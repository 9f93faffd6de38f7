// Writes E, the dilation, its vector-Jacobian product and the loss's gradient of fixed random
// inputs to a file. ctest runs it once per SIMD target (LOL_SIMD) and compares the files byte
// for byte with the scalar target's: the elementwise results are the same bits on every target.
#include <lol/lol.hpp>

#include <cstdio>
#include <random>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_FILE\n", argv[0]);
    return 2;
  }
  const int64_t b = 3, c = 2, h = 37, w = 45, n = b * c * h * w;  // odd sizes: vector tails
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::vector<float> prev(n), pred(n);
  for (float& v : prev)
    v = uniform(rng);
  for (int64_t k = 0; k < n; ++k)
    pred[k] = 0.7f * prev[(k + 3) % n];
  const lol::Shape shape{b, c, h, w, lol::Layout::nchw};
  std::vector<float> e(n), dilated(n), grad_dilate(n), grad_loss(n), grad_edges(n);
  const std::vector<int32_t> radius = {1, 4, 7};  // direct and van Herk paths
  lol::edges({}, shape, prev.data(), e.data());
  lol::edges_backward({}, shape, prev.data(), pred.data(), grad_edges.data());
  lol::dilate(shape, prev.data(), 5, dilated.data());
  lol::dilate_backward(shape, prev.data(), 2, pred.data(), grad_dilate.data());
  lol::LossInputs in;
  in.pred = pred.data();
  in.prev = prev.data();
  in.radius = radius.data();
  lol::LossOutputs out;
  out.grad_pred = grad_loss.data();
  lol::loss({}, shape, in, out);

  // The loss's gradient on frames that take each of the scatter's paths, one after another.
  std::vector<float> grad_scatter;
  auto append_gradient = [&](const lol::Shape& s, const float* frame_pred, const float* frame_prev,
                             const std::vector<int32_t>& radii) {
    std::vector<float> grad(s.batch * s.channels * s.height * s.width);
    lol::LossInputs frames_in;
    frames_in.pred = frame_pred;
    frames_in.prev = frame_prev;
    frames_in.radius = radii.data();
    lol::LossOutputs frames_out;
    frames_out.grad_pred = grad.data();
    lol::loss({}, s, frames_in, frames_out);
    grad_scatter.insert(grad_scatter.end(), grad.begin(), grad.end());
  };
  // Sprite frames (flat, with a few rectangles): the loss's vanish seeds are sparse, and go
  // straight into the gradient at their arg-max (dilate_kernels.inl), in their own order. AVX-512
  // lists them first, whose rows here end in a part of a vector (45) or do not (64).
  auto sprite_loss = [&](const lol::Shape& s, const std::vector<int32_t>& radii) {
    const int64_t sh = s.height, sw = s.width, count = s.batch * s.channels * sh * sw;
    std::vector<float> sprites_prev(count, -1.0f), sprites_pred(count, -1.0f);
    for (int64_t plane = 0; plane < s.batch * s.channels; ++plane) {
      for (int64_t k = 0; k < 2; ++k) {
        const int64_t top = (plane * 7 + k * 13) % (sh - 8);
        const int64_t left = (plane * 11 + k * 17) % (sw - 10);
        const float value = 0.25f * static_cast<float>(k + 1) + 0.1f * static_cast<float>(plane);
        for (int64_t i = top; i < top + 6; ++i) {
          for (int64_t j = left; j < left + 7; ++j) {
            sprites_prev[(plane * sh + i) * sw + j] = value;
            sprites_pred[(plane * sh + i) * sw + j + 2] = value;
          }
        }
      }
    }
    for (int64_t k = 0; k < count; ++k)
      sprites_pred[k] += 0.01f * uniform(rng);
    append_gradient(s, sprites_pred.data(), sprites_prev.data(), radii);
  };
  sprite_loss(shape, radius);
  sprite_loss({3, 2, 40, 64, lol::Layout::nchw}, {2, 4, 9});
  // Seeds dense in the first rows only (a band of stripes at the top of both frames, fainter in
  // pred, so that its E is on the ramp and below the cone's saturation): AVX-512 stops listing
  // there, counts the rest, finds the plane sparse and lists the rows after.
  const int64_t band_plane = 32 * 64;
  std::vector<float> band_prev(2 * band_plane, -1.0f), band_pred(2 * band_plane, -1.0f);
  for (int64_t k = 0; k < 2; ++k) {
    for (int64_t i = 0; i < 4; ++i) {
      for (int64_t j = 0; j < 64; ++j) {
        const float stripe = (j + k) / 2 % 2 ? 0.8f : -0.8f;
        band_prev[k * band_plane + i * 64 + j] = stripe;
        band_pred[k * band_plane + i * 64 + j] = 0.3f * stripe;
      }
    }
    for (int64_t i = 15; i < 22; ++i) {
      for (int64_t j = 20; j < 31; ++j) {
        band_prev[k * band_plane + i * 64 + j] = 0.5f;
        band_pred[k * band_plane + i * 64 + j + 2] = 0.5f;
      }
    }
  }
  for (float& v : band_pred)
    v += 0.01f * uniform(rng);
  append_gradient({2, 1, 32, 64, lol::Layout::nchw}, band_pred.data(), band_prev.data(), {4, 2});
  // Long runs of seeds with one arg-max: prev's rectangle has long straight edges, and pred only
  // faint dots near them, so that every seed along an edge routes to the dot in its window, a run
  // of up to 2r + 1 seeds (AVX-512 adds them in groups of up to four, across its 16-seed steps).
  auto dots_loss = [&](const lol::Shape& s, const std::vector<int32_t>& radii) {
    const int64_t sh = s.height, sw = s.width, count = s.batch * s.channels * sh * sw;
    std::vector<float> dots_prev(count, -1.0f), dots_pred(count, -1.0f);
    for (int64_t plane = 0; plane < s.batch * s.channels; ++plane) {
      float* p = dots_prev.data() + plane * sh * sw;
      float* q = dots_pred.data() + plane * sh * sw;
      for (int64_t i = 6 + plane; i < sh - 6; ++i) {
        for (int64_t j = 4; j < sw - 5 - plane; ++j)
          p[i * sw + j] = 0.6f;
      }
      for (int64_t i = 3 + plane; i < sh; i += 11) {
        for (int64_t j = 2 + 3 * plane; j < sw; j += 9 + plane)
          q[i * sw + j] = -0.55f + 0.02f * static_cast<float>((i + j) % 5);
      }
    }
    for (int64_t k = 0; k < count; ++k)
      dots_pred[k] += 0.005f * uniform(rng);
    append_gradient(s, dots_pred.data(), dots_prev.data(), radii);
  };
  dots_loss({3, 1, 40, 64, lol::Layout::nchw}, {3, 8, 12});
  dots_loss({2, 1, 33, 45, lol::Layout::nchw}, {4, 9});
  // Uniform frames in rows of whole vectors: seeds over the gather's limit at r = 3, and at
  // r = 8 more than AVX-512's lists hold at once (they are added as they fill up).
  append_gradient({2, 1, 24, 64, lol::Layout::nchw}, pred.data(), prev.data(), {8, 3});

  // E and its backward at more widths, where AVX-512 keeps each row's intermediate vectors in
  // registers: a masked vector alone (1, 7, 15), whole vectors (16: one; 48: three single ones;
  // 80: a group of four and one) and a masked vector after them (17, 45); one, two and nine rows;
  // Sobel and central differences.
  std::vector<float> more_widths;
  for (const int64_t width : {1, 7, 15, 16, 17, 45, 48, 80}) {
    for (const int64_t height : {1, 2, 9}) {
      for (const auto op : {lol::GradientOperator::sobel, lol::GradientOperator::central}) {
        const lol::Shape wide{2, 1, height, width, lol::Layout::nchw};
        const int64_t count = 2 * height * width;
        lol::Options o;
        o.gradient_operator = op;
        std::vector<float> e_wide(count), grad_wide(count);
        lol::edges(o, wide, prev.data(), e_wide.data());
        lol::edges_backward(o, wide, prev.data(), pred.data(), grad_wide.data());
        more_widths.insert(more_widths.end(), e_wide.begin(), e_wide.end());
        more_widths.insert(more_widths.end(), grad_wide.begin(), grad_wide.end());
      }
    }
  }

  std::FILE* file = std::fopen(argv[1], "wb");
  if (file == nullptr) return 1;
  for (const auto* v :
       {&e, &grad_edges, &dilated, &grad_dilate, &grad_loss, &grad_scatter, &more_widths}) {
    std::fwrite(v->data(), sizeof(float), v->size(), file);
  }
  std::printf("%s: wrote %s\n", lol::simd_target(), argv[1]);
  return std::fclose(file) == 0 ? 0 : 1;
}
