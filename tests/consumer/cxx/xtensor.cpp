// The component xtensor of the installed package: lol::xtensor's adaptors on xt::xtensor.
#include <cstddef>
#include <cstdio>

#include <lol/xtensor.hpp>

int main() {
  auto prev = xt::xtensor<float, 4>::from_shape({1, 1, 16, 16});
  prev.fill(-1.0f);
  auto pred = prev;
  for (std::size_t i = 5; i < 10; ++i) {
    for (std::size_t j = 0; j < 5; ++j) {
      prev(0, 0, i, 5 + j) = 1.0f;
      pred(0, 0, i, 10 + j) = 1.0f;  // moved by 5
    }
  }
  const lol::Options options;
  const lol::LossResult near = lol::loss(options, pred, prev, {6});
  const lol::LossResult far = lol::loss(options, pred, prev, {0});
  if (!(far.loss > near.loss) || far.grad_pred.shape() != pred.shape()) {
    std::fprintf(stderr, "xtensor consumer: L(r=0) = %g, L(r=6) = %g\n",
                 static_cast<double>(far.loss), static_cast<double>(near.loss));
    return 1;
  }
  std::printf("xtensor consumer: L(r=0) = %g > L(r=6) = %g\n", static_cast<double>(far.loss),
              static_cast<double>(near.loss));
  return 0;
}
