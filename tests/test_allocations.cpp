// Steady state allocates nothing: after a warm-up call, lol's operators and the loss make no heap
// allocation (their workspaces come from lol's pool, their threads from its thread pool).
// A separate executable, because it replaces the global operator new to count calls.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include <lol/lol.hpp>

#if defined(__GNUC__) && !defined(__clang__)
// GCC cannot see that these replacements pair malloc with free by design.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

namespace {
std::atomic<bool> counting{false};
std::atomic<int64_t> allocations{0};
}  // namespace

void* operator new(std::size_t bytes) {
  if (counting.load()) allocations.fetch_add(1);
  if (void* p = std::malloc(bytes ? bytes : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t bytes, std::align_val_t alignment) {
  if (counting.load()) allocations.fetch_add(1);
  const auto a = static_cast<std::size_t>(alignment);
  if (void* p = std::aligned_alloc(a, (bytes + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t bytes, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  if (counting.load()) allocations.fetch_add(1);
  const auto a = static_cast<std::size_t>(alignment);
  return std::aligned_alloc(a, (bytes + a - 1) / a * a);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace {

// The heap allocations of `call` once it has run twice.
template <class Call>
int64_t SteadyAllocations(Call&& call) {
  call();
  call();
  allocations.store(0);
  counting.store(true);
  call();
  counting.store(false);
  return allocations.load();
}

struct Batch {
  lol::Shape shape;
  std::vector<float> pred, prev, mask, grad, out, emerge, vanish;
  std::vector<int32_t> radius;
  std::vector<float> sigma;

  Batch(int64_t b, int64_t c, int64_t h, int64_t w, lol::Layout layout) {
    shape.batch = b, shape.channels = c, shape.height = h, shape.width = w, shape.layout = layout;
    const auto n = static_cast<size_t>(b * c * h * w);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> value(-1.0f, 1.0f);
    pred.resize(n), prev.resize(n), grad.resize(n), out.resize(n);
    for (size_t k = 0; k < n; ++k) {
      pred[k] = value(rng);
      prev[k] = value(rng);
    }
    mask.assign(static_cast<size_t>(h * w), 1.0f);
    radius.assign(static_cast<size_t>(b), 3);
    sigma.assign(static_cast<size_t>(b), 0.25f);
    emerge.resize(static_cast<size_t>(b)), vanish.resize(static_cast<size_t>(b));
  }
};

class SteadyState : public ::testing::TestWithParam<int32_t> {};

TEST_P(SteadyState, TheLossAllocatesNothing) {
  for (const auto layout : {lol::Layout::nchw, lol::Layout::nhwc}) {
    Batch x(4, 3, 32, 40, layout);
    lol::Options options;
    options.num_threads = GetParam();
    lol::LossInputs in{x.pred.data(), x.prev.data(), x.mask.data(), x.radius.data(),
                       x.sigma.data()};
    lol::LossOutputs with_grad{x.emerge.data(), x.vanish.data(), x.grad.data()};
    EXPECT_EQ(SteadyAllocations([&] { lol::loss(options, x.shape, in, with_grad); }), 0);
    EXPECT_EQ(SteadyAllocations([&] { lol::loss(options, x.shape, in); }), 0);
    x.radius.assign(x.radius.size(), 9);  // van Herk's path
    EXPECT_EQ(SteadyAllocations([&] { lol::loss(options, x.shape, in, with_grad); }), 0);
  }
}

TEST_P(SteadyState, TheOperatorsAllocateNothing) {
  Batch x(2, 3, 33, 47, lol::Layout::nchw);
  lol::Options options;
  options.num_threads = GetParam();
  const int32_t threads = GetParam();
  EXPECT_EQ(SteadyAllocations([&] { lol::edges(options, x.shape, x.pred.data(), x.out.data()); }),
            0);
  EXPECT_EQ(SteadyAllocations([&] {
              lol::edges_backward(options, x.shape, x.pred.data(), x.prev.data(), x.grad.data());
            }),
            0);
  for (const int32_t r : {2, 20}) {
    EXPECT_EQ(
        SteadyAllocations([&] { lol::dilate(x.shape, x.pred.data(), r, x.out.data(), threads); }),
        0);
    EXPECT_EQ(SteadyAllocations([&] {
                lol::dilate_backward(x.shape, x.pred.data(), r, x.prev.data(), x.grad.data(),
                                     threads);
              }),
              0);
  }
}

TEST_P(SteadyState, TheRadiusAllocatesNothing) {
  Batch x(2, 3, 33, 47, lol::Layout::nchw);
  lol::Options options;
  options.num_threads = GetParam();
  lol::RadiusOptions radius_options;
  std::vector<int32_t> radius(2);
  EXPECT_EQ(SteadyAllocations([&] {
              lol::light_cone_radius(options, radius_options, x.shape, x.prev.data(), x.pred.data(),
                                     x.mask.data(), radius.data());
            }),
            0);
}

INSTANTIATE_TEST_SUITE_P(Threads, SteadyState, ::testing::Values(1, 2, 0));

}  // namespace
