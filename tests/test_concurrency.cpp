// Concurrent calls into the C ABI (lol/lol.h, "Threads"). Eight threads call the loss (with its
// gradient), the light-cone radius and the mask estimator at once, on buffers of their own and on
// inputs and handles they all share read-only, with every lol thread count (their calls compete
// for the one thread pool and start threads of their own when it is busy). Every result must be
// the serial result bit for bit, and every failure's message the thread's own. Run under
// ThreadSanitizer by scripts/test_reliability.sh.
#include <lol/lol.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace {

constexpr int kThreads = 8;
constexpr int kIterations = 300;  // per thread: 2400 in all, each a dozen lol calls
constexpr int64_t kB = 2, kC = 3, kH = 20, kW = 24;
constexpr int64_t kCount = kB * kC * kH * kW, kPlane = kH * kW;

// A transition: full-contrast squares on a dark background, moved by up to `step` pixels, with
// faint noise; prev and next are (kB, kC, kH, kW) in `layout`.
struct Transition {
  std::vector<float> prev, next;
};

Transition MakeTransition(uint32_t seed, int step, int32_t layout) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> corner(0, 15), shift(-step, step);
  std::uniform_real_distribution<float> noise(-0.01f, 0.01f);
  Transition t;
  t.prev.assign(kCount, 0.0f);
  t.next.assign(kCount, 0.0f);
  for (int64_t b = 0; b < kB; ++b) {
    const int top = corner(rng), left = corner(rng);
    const int dy = shift(rng), dx = shift(rng);
    for (int64_t c = 0; c < kC; ++c) {
      for (int64_t i = 0; i < kH; ++i) {
        for (int64_t j = 0; j < kW; ++j) {
          const bool in_prev = i >= top && i < top + 5 && j >= left && j < left + 6;
          const bool in_next =
              i >= top + dy && i < top + dy + 5 && j >= left + dx && j < left + dx + 6;
          const int64_t at = layout == LOL_LAYOUT_NCHW ? ((b * kC + c) * kH + i) * kW + j
                                                       : ((b * kH + i) * kW + j) * kC + c;
          t.prev[at] = (in_prev ? 0.9f : -0.9f) + noise(rng);
          t.next[at] = (in_next ? 0.9f : -0.9f) + noise(rng);
        }
      }
    }
  }
  return t;
}

std::vector<float> MakeMask(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(0.0f, 1.0f);
  std::vector<float> mask(kPlane);
  for (float& m : mask)
    m = value(rng);
  return mask;
}

template <class T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

// What one loss call returns.
struct LossResult {
  std::vector<float> value = std::vector<float>(1), emerge = std::vector<float>(kB),
                     vanish = std::vector<float>(kB), grad = std::vector<float>(kCount);
  bool operator==(const LossResult& o) const {
    return SameBits(value, o.value) && SameBits(emerge, o.emerge) && SameBits(vanish, o.vanish) &&
           SameBits(grad, o.grad);
  }
};

// The inputs of one thread (or the shared ones) and the serial results for them.
struct Work {
  lol_options options;
  lol_shape shape;
  Transition transition;
  std::vector<float> mask, sigma;
  std::vector<int32_t> radius;

  LossResult loss;
  std::vector<int32_t> light_cone = std::vector<int32_t>(kB);

  int Loss(LossResult& out) const {
    return lol_loss(&options, &shape, transition.next.data(), transition.prev.data(), mask.data(),
                    radius.data(), sigma.data(), out.value.data(), out.emerge.data(),
                    out.vanish.data(), out.grad.data());
  }
  int Radius(std::vector<int32_t>& out) const {
    lol_radius_options ro;
    lol_radius_options_default(&ro);
    ro.quantile = 0.9f;
    ro.symmetric = 1;
    return lol_light_cone_radius(&options, &ro, &shape, transition.prev.data(),
                                 transition.next.data(), mask.data(), out.data());
  }
};

Work MakeWork(uint32_t seed, int32_t layout, int32_t num_threads) {
  Work w;
  lol_options_default(&w.options);
  w.options.num_threads = num_threads;
  w.options.cone_sharpness = seed % 2 ? 1.0f : 0.25f;
  w.shape = {kB, kC, kH, kW, layout};
  w.transition = MakeTransition(seed, 3, layout);
  w.mask = MakeMask(seed + 1000);
  w.sigma = {0.1f * static_cast<float>(seed % 5), 0.3f};
  w.radius = {static_cast<int32_t>(seed % 4), 1};
  EXPECT_EQ(w.Loss(w.loss), LOL_OK) << lol_last_error();
  EXPECT_EQ(w.Radius(w.light_cone), LOL_OK) << lol_last_error();
  return w;
}

std::vector<uint8_t> Save(const lol_mask_estimator* e) {
  size_t size = 0;
  EXPECT_EQ(lol_mask_estimator_save(e, nullptr, 0, &size), LOL_OK);
  std::vector<uint8_t> bytes(size);
  EXPECT_EQ(lol_mask_estimator_save(e, bytes.data(), bytes.size(), &size), LOL_OK);
  return bytes;
}

// The estimator's transitions of thread t, iteration i: a few fixed ones, repeated.
const Transition& EstimatorInput(const std::vector<Transition>& inputs, int t, int i) {
  return inputs[static_cast<size_t>((t + i) % static_cast<int>(inputs.size()))];
}

TEST(Concurrency, EightThreadsGetTheSerialResultsBitForBit) {
  // Serial results first, on this thread alone.
  const Work shared = MakeWork(7, LOL_LAYOUT_NCHW, 0);
  std::vector<Work> own;
  for (int t = 0; t < kThreads; ++t) {
    // Thread counts 0 (all cores), 1 and 2; both layouts.
    own.push_back(
        MakeWork(100 + static_cast<uint32_t>(t), t % 2 ? LOL_LAYOUT_NHWC : LOL_LAYOUT_NCHW, t % 3));
  }
  std::vector<Transition> estimator_inputs;
  for (uint32_t k = 0; k < 5; ++k)
    estimator_inputs.push_back(MakeTransition(500 + k, 2, LOL_LAYOUT_NCHW));
  const lol_shape estimator_shape = {kB, kC, kH, kW, LOL_LAYOUT_NCHW};

  // A shared estimator (read-only below) and a shared histogram.
  lol_mask_estimator* shared_estimator = nullptr;
  ASSERT_EQ(lol_mask_estimator_create(nullptr, kH, kW, &shared_estimator), LOL_OK);
  for (const Transition& t : estimator_inputs) {
    ASSERT_EQ(lol_mask_estimator_add(shared_estimator, nullptr, &estimator_shape, t.prev.data(),
                                     t.next.data()),
              LOL_OK);
  }
  std::vector<float> shared_mask(kPlane);
  int32_t shared_reference = -1;
  ASSERT_EQ(lol_mask_estimator_finalize(shared_estimator, shared_mask.data(), &shared_reference),
            LOL_OK);
  const std::vector<uint8_t> shared_saved = Save(shared_estimator);
  lol_radius_histogram* shared_histogram = nullptr;
  ASSERT_EQ(lol_radius_histogram_create(&shared_histogram), LOL_OK);
  const std::vector<int32_t> radii = {0, 1, 1, 2, 3, 5, 8, 13};
  ASSERT_EQ(lol_radius_histogram_add(shared_histogram, radii.data(), 8), LOL_OK);
  int32_t shared_quantile = -1;
  ASSERT_EQ(lol_radius_histogram_quantile(shared_histogram, 0.75f, &shared_quantile), LOL_OK);

  // Each thread's own estimator after all its iterations, serially.
  std::vector<std::vector<uint8_t>> own_saved(kThreads);
  std::vector<std::vector<float>> own_mask(kThreads, std::vector<float>(kPlane));
  for (int t = 0; t < kThreads; ++t) {
    lol_mask_estimator* e = nullptr;
    ASSERT_EQ(lol_mask_estimator_create(nullptr, kH, kW, &e), LOL_OK);
    for (int i = 0; i < kIterations; ++i) {
      const Transition& in = EstimatorInput(estimator_inputs, t, i);
      ASSERT_EQ(lol_mask_estimator_add(e, &own[t].options, &estimator_shape, in.prev.data(),
                                       in.next.data()),
                LOL_OK);
    }
    own_saved[t] = Save(e);
    ASSERT_EQ(lol_mask_estimator_finalize(e, own_mask[t].data(), nullptr), LOL_OK);
    lol_mask_estimator_destroy(e);
  }

  std::atomic<int> mismatches{0};
  std::vector<std::string> first_problem(kThreads);
  auto report = [&](int t, const std::string& what) {
    if (mismatches.fetch_add(1) < 1000 && first_problem[t].empty()) first_problem[t] = what;
  };
  std::atomic<int> ready{0};
  auto body = [&](int t) {
    const Work& mine = own[t];
    lol_mask_estimator* estimator = nullptr;
    if (lol_mask_estimator_create(nullptr, kH, kW, &estimator) != LOL_OK) {
      report(t, "create failed");
      return;
    }
    // Start together, so that the calls really overlap.
    ready.fetch_add(1);
    while (ready.load() < kThreads) {
      std::this_thread::yield();
    }
    LossResult loss;
    std::vector<int32_t> light_cone(kB);
    std::vector<float> mask(kPlane);
    for (int i = 0; i < kIterations; ++i) {
      const std::string at = "iteration " + std::to_string(i) + ": ";
      if (mine.Loss(loss) != LOL_OK || !(loss == mine.loss)) report(t, at + "own loss differs");
      if (shared.Loss(loss) != LOL_OK || !(loss == shared.loss)) {
        report(t, at + "shared loss differs");
      }
      if (mine.Radius(light_cone) != LOL_OK || light_cone != mine.light_cone) {
        report(t, at + "own radius differs");
      }
      if (shared.Radius(light_cone) != LOL_OK || light_cone != shared.light_cone) {
        report(t, at + "shared radius differs");
      }
      const Transition& in = EstimatorInput(estimator_inputs, t, i);
      if (lol_mask_estimator_add(estimator, &mine.options, &estimator_shape, in.prev.data(),
                                 in.next.data()) != LOL_OK) {
        report(t, at + "add failed");
      }
      int32_t reference = -1;
      if (lol_mask_estimator_finalize(shared_estimator, mask.data(), &reference) != LOL_OK ||
          !SameBits(mask, shared_mask) || reference != shared_reference) {
        report(t, at + "shared finalize differs");
      }
      if (i % 16 == 0 && Save(shared_estimator) != shared_saved) {
        report(t, at + "shared save differs");
      }
      int32_t q = -1;
      if (lol_radius_histogram_quantile(shared_histogram, 0.75f, &q) != LOL_OK ||
          q != shared_quantile) {
        report(t, at + "shared quantile differs");
      }
      // A failure whose message names this thread's own value, read back at once.
      const lol_shape bad = {kB, kC, kH, -(t + 1), LOL_LAYOUT_NCHW};
      float out = 0.0f;
      if (lol_dilate(&bad, &out, 0, &out) != LOL_ERR_SHAPE ||
          std::string(lol_last_error()) !=
              "lol_dilate: shape.width = " + std::to_string(-(t + 1)) + ", must be > 0") {
        report(t, at + "message is not this thread's: " + lol_last_error());
      }
    }
    if (Save(estimator) != own_saved[t]) report(t, "own estimator's counts differ");
    if (lol_mask_estimator_finalize(estimator, mask.data(), nullptr) != LOL_OK ||
        !SameBits(mask, own_mask[t])) {
      report(t, "own estimator's mask differs");
    }
    lol_mask_estimator_destroy(estimator);
  };

  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back(body, t);
  for (auto& thread : threads)
    thread.join();

  EXPECT_EQ(mismatches.load(), 0);
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_EQ(first_problem[t], "") << "thread " << t;
  }
  lol_radius_histogram_destroy(shared_histogram);
  lol_mask_estimator_destroy(shared_estimator);
}

// The workers share the planes out from both ends (the caller from the front, the others from the
// back): every plane must be done, once. E of a (planes, 1, 4, 5) batch whose planes differ, on
// every worker count against one thread, the output starting as NaN: a plane left out stays NaN,
// and one done twice is a data race that ThreadSanitizer reports. Plane counts around the worker
// counts, where the two ends meet, and workers beyond this machine's cores (they get threads of
// their own).
TEST(Concurrency, EveryPlaneIsDoneOnceForEveryWorkerCount) {
  for (const int64_t planes : {1, 2, 3, 4, 5, 7, 8, 9, 16, 17, 33, 100}) {
    const lol_shape shape{planes, 1, 4, 5, LOL_LAYOUT_NCHW};
    std::vector<float> x(static_cast<size_t>(planes * 20));
    for (size_t p = 0; p < x.size(); ++p)
      x[p] = static_cast<float>((p * 7919) % 23) / 11.0f - 1.0f;
    auto edges = [&](int32_t threads) {
      lol_options options;
      lol_options_default(&options);
      options.num_threads = threads;
      std::vector<float> e(x.size(), std::nanf(""));
      EXPECT_EQ(lol_edges(&options, &shape, x.data(), e.data()), LOL_OK) << lol_last_error();
      return e;
    };
    const std::vector<float> serial = edges(1);
    for (const float v : serial)
      ASSERT_FALSE(std::isnan(v));
    for (const int32_t threads : {2, 3, 4, 8, 16})
      EXPECT_TRUE(SameBits(edges(threads), serial))
          << planes << " planes, " << threads << " threads";
  }
}

}  // namespace
