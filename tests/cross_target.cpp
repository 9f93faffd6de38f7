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
  std::FILE* file = std::fopen(argv[1], "wb");
  if (file == nullptr) return 1;
  for (const auto* v : {&e, &grad_edges, &dilated, &grad_dilate, &grad_loss}) {
    std::fwrite(v->data(), sizeof(float), v->size(), file);
  }
  std::printf("%s: wrote %s\n", lol::simd_target(), argv[1]);
  return std::fclose(file) == 0 ? 0 : 1;
}
