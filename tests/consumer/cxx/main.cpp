// A C++17 program that knows lol only by its installed headers and library (tests/consumer): the
// library it runs with is the one its headers describe, the loss of a square that moves inside
// its light cone is 0 and outside it is not, lol::Error thrown inside liblol is caught here by
// its type, and a class of the API (RadiusHistogram) works across the boundary.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <lol/lol.hpp>

namespace {

constexpr int64_t kBatch = 2, kHeight = 16, kWidth = 16;

void draw_square(float* frame, int64_t top, int64_t left) {
  for (int64_t i = 0; i < kHeight; ++i) {
    for (int64_t j = 0; j < kWidth; ++j) {
      const bool inside = i >= top && i < top + 5 && j >= left && j < left + 5;
      frame[i * kWidth + j] = inside ? 1.0f : -1.0f;
    }
  }
}

int fail(const std::string& message) {
  std::fprintf(stderr, "C++ consumer: %s\n", message.c_str());
  return 1;
}

}  // namespace

int main() {
  const std::string header_version = std::to_string(LOL_VERSION_MAJOR) + "." +
                                     std::to_string(LOL_VERSION_MINOR) + "." +
                                     std::to_string(LOL_VERSION_PATCH);
  if (lol::version_string() != header_version) {
    return fail(std::string("library ") + lol::version_string() + ", headers " + header_version);
  }
#ifdef LOL_CONSUMER_PACKAGE_VERSION
  if (header_version != LOL_CONSUMER_PACKAGE_VERSION) {
    return fail("package " LOL_CONSUMER_PACKAGE_VERSION ", headers " + header_version);
  }
#endif

  const lol::Shape shape{kBatch, 1, kHeight, kWidth, lol::Layout::nchw};
  std::vector<float> prev(kBatch * kHeight * kWidth), pred(prev.size()), grad(prev.size());
  draw_square(prev.data(), 5, 5);
  draw_square(prev.data() + kHeight * kWidth, 5, 5);
  draw_square(pred.data(), 5, 6);                      // moved by 1: inside the cone of radius 1
  draw_square(pred.data() + kHeight * kWidth, 5, 10);  // moved by 5: outside
  const std::vector<int32_t> radius{1, 1};
  lol::Options options;
  options.reduction = lol::Reduction::sum;
  options.cone_sharpness = 0.01f;  // the support form: a move inside the cone costs exactly 0
  lol::LossInputs in;
  in.pred = pred.data();
  in.prev = prev.data();
  in.radius = radius.data();
  float emerge[kBatch], vanish[kBatch];
  lol::LossOutputs out;
  out.emerge = emerge;
  out.vanish = vanish;
  out.grad_pred = grad.data();
  const float loss = lol::loss(options, shape, in, out);
  if (!(emerge[0] == 0.0f && vanish[0] == 0.0f && emerge[1] > 0.0f && vanish[1] > 0.0f)) {
    return fail("emerge " + std::to_string(emerge[0]) + " " + std::to_string(emerge[1]) +
                ", vanish " + std::to_string(vanish[0]) + " " + std::to_string(vanish[1]));
  }

  // lol::Error's typeinfo is exported: it is caught by its type out of the shared library.
  try {
    lol::Shape bad = shape;
    bad.height = 0;
    lol::loss(options, bad, in);
    return fail("height 0 did not throw");
  } catch (const lol::Error& e) {
    if (e.status() != lol::Status::shape || std::string(e.what()).empty()) {
      return fail(std::string("height 0 threw ") + lol::status_string(e.status()));
    }
  } catch (const std::exception& e) {
    return fail(std::string("height 0 threw something else than lol::Error: ") + e.what());
  }

  lol::RadiusHistogram histogram;
  const int32_t radii[] = {1, 2, 2, 7};
  histogram.add(radii, 4);
  if (histogram.total() != 4 || histogram.quantile(0.5) != 2 || histogram.quantile(1.0) != 7) {
    return fail("RadiusHistogram");
  }

  std::printf("C++ consumer: lol %s (%s), L = %g\n", lol::version_string(), lol::simd_target(),
              static_cast<double>(loss));
  return 0;
}
