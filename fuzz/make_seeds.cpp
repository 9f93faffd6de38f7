// Writes the fuzzers' seed corpora: DIR/<harness>/seed-<name>, a few inputs per harness that
// decode (fuzz_common.hpp's Input) into meaningful calls: sprite frames that move, both
// layouts, masks and sigma, and valid saved mask estimators (made with the lol API) for the
// loader. fuzz/corpus/ holds what this wrote; scripts/test_reliability.sh also runs it into the
// build tree, so that the loader's seeds follow the saved format of the library under test.
//
//   lol_fuzz_seeds DIR
#include <lol/lol.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

using Bytes = std::vector<uint8_t>;

// Encoders mirroring Input (fuzz_common.hpp).
struct Encoder {
  Bytes b;
  Encoder& byte(uint8_t v) {
    b.push_back(v);
    return *this;
  }
  Encoder& u64(uint64_t v) {
    for (int k = 0; k < 8; ++k)
      b.push_back(static_cast<uint8_t>(v >> (8 * k)));
    return *this;
  }
  Encoder& size(int64_t v) { return byte(0).byte(static_cast<uint8_t>(v - 1)); }  // 1 .. max
  Encoder& integer(int32_t v, int32_t lo) { return byte(0).byte(static_cast<uint8_t>(v - lo)); }
  Encoder& number(float v, float lo, float hi) {
    return byte(0).byte(static_cast<uint8_t>((v - lo) / (hi - lo) * 255.0f + 0.5f));
  }
  Encoder& default_options() { return byte(0); }
  // options(): value range [-1, 1], Sobel or central, t, kappa, sigma_gate 1, lambda 0.5, mean,
  // num_threads, check_finite 1.
  Encoder& options(int32_t op, float t, float kappa, int32_t threads) {
    byte(8);
    number(-1.0f, -2.0f, 0.0f).number(1.0f, 0.1f, 2.0f);
    integer(op, 0).number(t, 0.0f, 0.5f).number(kappa, 0.01f, 1.0f);
    number(1.0f, 0.1f, 2.0f).number(0.5f, 0.0f, 1.0f).integer(0, 0);
    return integer(threads, 0).integer(1, 0);
  }
  Encoder& shape(int64_t batch, int64_t channels, int64_t h, int64_t w, uint8_t layout) {
    return size(batch).size(channels).size(h).size(w).byte(layout);
  }
  // fill() mode 1: two levels, one bit per element; a square at (top, left) moved by (dy, dx).
  Encoder& sprites(int64_t planes, int64_t h, int64_t w, int top, int left) {
    byte(1);
    std::vector<bool> bits;
    for (int64_t p = 0; p < planes; ++p) {
      for (int64_t i = 0; i < h; ++i) {
        for (int64_t j = 0; j < w; ++j)
          bits.push_back(i >= top && i < top + 4 && j >= left + p && j < left + p + 5);
      }
    }
    for (size_t k = 0; k < bits.size(); k += 64) {
      uint64_t word = 0;
      for (size_t m = 0; m < 64 && k + m < bits.size(); ++m)
        word |= static_cast<uint64_t>(bits[k + m]) << m;
      u64(word);
    }
    return *this;
  }
  // fill() mode 0: one byte per element, a smooth ramp.
  Encoder& ramp(int64_t n) {
    byte(0);
    for (int64_t k = 0; k < n; ++k)
      byte(static_cast<uint8_t>((k * 37) % 256));
    return *this;
  }
};

void write(const std::filesystem::path& dir, const std::string& harness, const std::string& name,
           const Bytes& bytes) {
  std::filesystem::create_directories(dir / harness);
  std::ofstream out(dir / harness / ("seed-" + name), std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

Bytes saved_estimator(int32_t reference_radius, int64_t h, int64_t w, int transitions) {
  lol_mask_options o;
  lol_mask_options_default(&o);
  o.reference_radius = reference_radius;
  o.min_count = 1;
  lol_mask_estimator* e = nullptr;
  if (lol_mask_estimator_create(&o, h, w, &e) != LOL_OK) return {};
  std::vector<float> prev(static_cast<size_t>(h * w)), next(prev.size());
  for (int t = 0; t < transitions; ++t) {
    for (int64_t i = 0; i < h; ++i) {
      for (int64_t j = 0; j < w; ++j) {
        prev[static_cast<size_t>(i * w + j)] = (j + t) % 4 < 2 ? 1.0f : -1.0f;
        next[static_cast<size_t>(i * w + j)] = (i + j + 2 * t) % 5 < 2 ? 1.0f : -1.0f;
      }
    }
    const lol_shape s = {1, 1, h, w, LOL_LAYOUT_NCHW};
    lol_mask_estimator_add(e, nullptr, &s, prev.data(), next.data());
  }
  size_t size = 0;
  lol_mask_estimator_save(e, nullptr, 0, &size);
  Bytes bytes(size);
  lol_mask_estimator_save(e, bytes.data(), size, &size);
  lol_mask_estimator_destroy(e);
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];

  // fuzz_loss: options, shape, pred, prev, radii, the optional byte (sigma, mask), sigma, mask.
  {
    Encoder e;
    e.default_options().shape(2, 3, 16, 16, 0).sprites(6, 16, 16, 5, 6).sprites(6, 16, 16, 5, 5);
    e.integer(1, 0).integer(4, 0).byte(0);
    write(dir, "loss", "sprites-nchw", e.b);
    Encoder f;
    f.options(1, 0.1f, 0.05f, 2).shape(3, 2, 12, 20, 1).sprites(6, 12, 20, 3, 9);
    f.sprites(6, 12, 20, 4, 3).integer(0, 0).integer(2, 0).integer(9, 0).byte(3);
    for (int b = 0; b < 3; ++b)
      f.number(0.3f * static_cast<float>(b), 0.0f, 2.0f);
    for (int p = 0; p < 12 * 20; ++p)
      f.number(p % 3 == 0 ? 0.0f : 1.0f, 0.0f, 1.0f);
    write(dir, "loss", "central-nhwc-mask-sigma", f.b);
    Encoder g;
    g.default_options().shape(1, 1, 9, 7, 0).ramp(63).ramp(63).integer(30, 0).byte(16);
    write(dir, "loss", "ramp-value-only", g.b);
  }
  // fuzz_operators: op, options, shape, radius, x, g, alias.
  for (uint8_t op = 0; op < 4; ++op) {
    Encoder e;
    e.byte(op).default_options().shape(2, 2, 14, 18, op % 2).integer(op < 2 ? 1 : 9, 0);
    e.sprites(4, 14, 18, 4, 4).ramp(4 * 14 * 18).byte(0);
    write(dir, "operators", "op" + std::to_string(op), e.b);
  }
  // fuzz_light_cone: options, radius options, shape, prev, next, optional (mask).
  {
    Encoder e;
    e.default_options().byte(0).shape(2, 3, 16, 16, 0).sprites(6, 16, 16, 4, 4);
    e.sprites(6, 16, 16, 6, 7).byte(0);
    write(dir, "light_cone", "sprites-defaults", e.b);
    Encoder f;
    f.options(0, 0.05f, 1.0f, 2).byte(4).number(0.9f, 0.0f, 1.0f).number(0.5f, 0.0f, 1.0f);
    f.integer(1, 0).integer(5, -1).shape(1, 2, 20, 12, 1).sprites(2, 20, 12, 2, 2);
    f.sprites(2, 20, 12, 9, 3).byte(1);
    for (int p = 0; p < 20 * 12; ++p)
      f.number(p % 4 == 0 ? 0.2f : 1.0f, 0.0f, 1.0f);
    write(dir, "light_cone", "quantile-symmetric-cap-mask", f.b);
  }
  // fuzz_histogram: steps of (what, arguments).
  {
    Encoder e;
    e.byte(0 << 2 | 0).byte(8);  // add 8 radii to histogram 0
    for (uint8_t r : {0, 1, 1, 2, 3, 5, 8, 13})
      e.byte(0).byte(r);
    e.byte(0 << 2 | 1).byte(3).byte(0).byte(7).byte(0).byte(7).byte(0).byte(30);  // 3 into 1
    e.byte(1 << 2 | 0 | 2);                                                       // merge 1 into 0
    e.byte(2 << 2 | 0).number(0.5f, 0.0f, 1.0f).byte(2 << 2 | 1).number(0.9f, 0.0f, 1.0f);
    e.byte(1 << 2 | 0);  // merge 0 into itself
    e.byte(3 << 2 | 0);
    write(dir, "histogram", "add-merge-quantile", e.b);
  }
  // fuzz_mask_estimator: create (options, h, w), the same again, steps.
  {
    Encoder e;
    e.byte(0).size(10).size(12).byte(1);  // defaults, (10, 12), a second one alike
    e.byte(0 << 2 | 0).default_options().shape(2, 2, 10, 12, 0).byte(0);
    e.sprites(4, 10, 12, 2, 3).sprites(4, 10, 12, 3, 5);
    e.byte(0 << 2 | 1).default_options().shape(1, 1, 10, 12, 1).byte(0);
    e.sprites(1, 10, 12, 6, 1).sprites(1, 10, 12, 1, 6);
    e.byte(1 << 2 | 0 | 2).byte(2 << 2 | 0).byte(2 << 2 | 1);
    write(dir, "mask_estimator", "defaults-add-merge-finalize", e.b);
    Encoder f;
    f.byte(4).integer(2, -1).number(0.9f, 0.0f, 1.0f).number(0.05f, 0.0f, 0.2f);
    f.number(0.5f, 0.1f, 1.0f).number(0.25f, 0.0f, 1.0f).byte(0).byte(3).size(7).size(5).byte(1);
    f.byte(0 << 2 | 0).options(1, 0.1f, 0.5f, 1).shape(2, 1, 7, 5, 1).byte(0);
    f.sprites(2, 7, 5, 1, 1).sprites(2, 7, 5, 3, 0).byte(2 << 2 | 0);
    write(dir, "mask_estimator", "given-radius-nhwc", f.b);
  }
  // fuzz_mask_load: the mode byte, then a saved estimator.
  const struct {
    int32_t r_ref;
    int64_t h, w;
    int transitions;
    uint8_t mode;
    const char* name;
  } saves[] = {{-1, 3, 4, 12, 0, "chosen-radius"},
               {-1, 4, 3, 9, 7, "chosen-radius-fix-merge-add"},
               {3, 8, 5, 20, 2, "given-radius-merge"},
               {-1, 1, 1, 0, 1, "empty-1x1-fix"},
               {0, 4, 4, 3, 5, "radius-0-fix-add"}};
  for (const auto& s : saves) {
    Bytes bytes = {s.mode};
    const Bytes saved = saved_estimator(s.r_ref, s.h, s.w, s.transitions);
    if (saved.empty()) return 1;
    bytes.insert(bytes.end(), saved.begin(), saved.end());
    write(dir, "mask_load", s.name, bytes);
  }
  return 0;
}
