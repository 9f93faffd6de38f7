// lol/xtensor.hpp: the xtensor adaptors give the pointer API's numbers and reject what is not a
// contiguous 4-d float tensor.
#include <gtest/gtest.h>

#include <lol/xtensor.hpp>

#include <xtensor/xview.hpp>

#include <random>

namespace {

xt::xtensor<float, 4> sprites(std::size_t b, std::size_t c, std::size_t h, std::size_t w,
                              std::size_t shift) {
  xt::xtensor<float, 4> x = xt::xtensor<float, 4>::from_shape({b, c, h, w});
  x.fill(-1.0f);
  for (std::size_t s = 0; s < b; ++s)
    for (std::size_t k = 0; k < c; ++k)
      for (std::size_t i = 3; i < 9 && i < h; ++i)
        for (std::size_t j = 4 + shift; j < 11 + shift && j < w; ++j)
          x(s, k, i, j) = 0.5f;
  return x;
}

TEST(Xtensor, LossMatchesThePointerApi) {
  const auto prev = sprites(2, 3, 16, 18, 0), pred = sprites(2, 3, 16, 18, 3);
  const std::vector<int32_t> radius = {1, 4};
  xt::xtensor<float, 2> mask = xt::ones<float>({16, 18});
  mask(0, 0) = 0.5f;
  const std::vector<float> sigma = {0.1f, 0.3f};
  const lol::Options options;
  const auto r = lol::loss(options, pred, prev, radius, lol::Layout::nchw, &mask, sigma);

  std::vector<float> emerge(2), vanish(2), grad(pred.size());
  lol::LossInputs in;
  in.pred = pred.data();
  in.prev = prev.data();
  in.mask = mask.data();
  in.radius = radius.data();
  in.sigma = sigma.data();
  const float expect = lol::loss(options, {2, 3, 16, 18, lol::Layout::nchw}, in,
                                 {emerge.data(), vanish.data(), grad.data()});
  EXPECT_EQ(r.loss, expect);
  EXPECT_GT(r.loss, 0.0f);
  for (std::size_t b = 0; b < 2; ++b) {
    EXPECT_EQ(r.emerge(b), emerge[b]);
    EXPECT_EQ(r.vanish(b), vanish[b]);
  }
  ASSERT_EQ(r.grad_pred.size(), grad.size());
  for (std::size_t q = 0; q < grad.size(); ++q)
    EXPECT_EQ(r.grad_pred.data()[q], grad[q]);
}

TEST(Xtensor, AdaptedCallerMemoryAndNhwc) {
  // (B, H, W, C) caller memory through xt::adapt, no copy on lol's side.
  std::vector<float> prev(1 * 12 * 12 * 2, -1.0f), pred(prev.size(), -1.0f);
  for (std::size_t i = 4; i < 8; ++i)
    for (std::size_t j = 4; j < 8; ++j)
      for (std::size_t c = 0; c < 2; ++c) {
        prev[(i * 12 + j) * 2 + c] = 1.0f;
        pred[(i * 12 + j + 1) * 2 + c] = 1.0f;
      }
  const std::array<std::size_t, 4> shape = {1, 12, 12, 2};
  const auto prev_view = xt::adapt(prev.data(), prev.size(), xt::no_ownership(), shape);
  const auto pred_view = xt::adapt(pred.data(), pred.size(), xt::no_ownership(), shape);
  lol::Options options;
  options.cone_sharpness = 1e-3f;
  const auto inside = lol::loss(options, pred_view, prev_view, {1}, lol::Layout::nhwc);
  const auto outside = lol::loss(options, pred_view, prev_view, {0}, lol::Layout::nhwc);
  EXPECT_EQ(inside.loss, 0.0f);
  EXPECT_GT(outside.loss, 0.0f);
  const auto e = lol::edges(options, prev_view, lol::Layout::nhwc);
  EXPECT_EQ(e.shape()[3], 2u);
  const auto d = lol::dilate(prev_view, 2, lol::Layout::nhwc);
  EXPECT_EQ(d(0, 2, 2, 1), 1.0f);
}

TEST(Xtensor, RejectsNonContiguousAndWrongRank) {
  const auto x = sprites(2, 3, 8, 8, 0);
  const auto strided = xt::view(x, xt::all(), xt::all(), xt::all(), xt::range(0, 8, 2));
  const xt::xtensor<float, 4> copy = strided;  // contiguous again: fine
  EXPECT_NO_THROW(lol::edges({}, copy));
  xt::xarray<float> three_d = xt::zeros<float>({3, 8, 8});
  try {
    lol::edges({}, three_d);
    FAIL() << "expected lol::Error";
  } catch (const lol::Error& e) {
    EXPECT_EQ(e.status(), lol::Status::shape);
    EXPECT_NE(std::string(e.what()).find("x has 3 dimensions"), std::string::npos) << e.what();
  }
  xt::xarray<float, xt::layout_type::column_major> column_major = xt::zeros<float>({2, 3, 4, 5});
  EXPECT_THROW(lol::edges({}, column_major), lol::Error);
  EXPECT_THROW(lol::loss({}, x, x, {1}), lol::Error) << "one radius for a batch of two";
}

}  // namespace
