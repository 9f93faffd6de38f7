// The C ABI when memory runs out.
//
// This executable replaces the global operator new and delete (every allocation lol makes goes
// through them: liblol binds to this executable's definitions, and the workspace pool's aligned
// blocks use the aligned nothrow form) with versions that fail on demand: the k-th allocation
// of a call only, or the k-th and every later one. For every entry point that allocates, each k
// in turn until a call completes with no failure injected, the call must return either LOL_OK
// with the right results (a failure it can work around: a pool thread that cannot be started)
// or LOL_ERR_OUT_OF_MEMORY with a message naming the function, every output and handle
// untouched. Allocations made inside lol calls are counted while they live: sweeping a second
// time must leave exactly as many alive as the first sweep did (the pools fill once; a leak
// would grow). In the ASan build LeakSanitizer checks every process at exit as well.
//
// Each test runs in a process of its own (gtest_discover_tests in tests/CMakeLists.txt), so that
// the pools start empty and the first sweep reaches the allocation of every workspace block.
#include <lol/lol.h>

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <new>
#include <string>
#include <vector>

// ---- The failing allocator ---------------------------------------------------------------------

namespace {

std::atomic<int64_t> countdown{-1};   // allocations left before one fails; -1: none fails
std::atomic<bool> persistent{false};  // once one failed, every later one fails too
std::atomic<int64_t> failures{0};     // failures injected so far
std::atomic<bool> tracking{false};    // count what is allocated now (inside lol calls)
std::atomic<int64_t> live{0};         // tracked allocations not yet freed

bool ShouldFail() noexcept {
  int64_t left = countdown.load();
  for (;;) {
    if (left < 0) return false;
    if (left == 0) {
      if (persistent.load() || countdown.compare_exchange_weak(left, -1)) {
        failures.fetch_add(1);
        return true;
      }
      continue;
    }
    if (countdown.compare_exchange_weak(left, left - 1)) return false;
  }
}

// Every block starts with a header just before the caller's pointer: whether it is tracked, and
// the distance back to what posix_memalign returned.
struct Header {
  uint64_t tracked;
  uint64_t offset;
};
static_assert(sizeof(Header) == 16, "the header keeps 16-byte alignment");

void* Allocate(size_t size, size_t alignment) noexcept {
  if (ShouldFail()) return nullptr;
  const size_t align = alignment > sizeof(Header) ? alignment : sizeof(Header);
  void* base = nullptr;
  if (posix_memalign(&base, align, align + size) != 0) return nullptr;
  char* user = static_cast<char*>(base) + align;
  Header* header = reinterpret_cast<Header*>(user) - 1;
  header->tracked = tracking.load() ? 1 : 0;
  header->offset = align;
  if (header->tracked) live.fetch_add(1);
  return user;
}

void Release(void* pointer) noexcept {
  if (pointer == nullptr) return;
  const Header* header = static_cast<Header*>(pointer) - 1;
  if (header->tracked) live.fetch_sub(1);
  std::free(static_cast<char*>(pointer) - header->offset);
}

void* AllocateOrThrow(size_t size, size_t alignment) {
  void* p = Allocate(size, alignment);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

constexpr size_t kDefault = alignof(std::max_align_t);

}  // namespace

// Every form, so that no sanitizer runtime's operator new is linked in beside these.
void* operator new(size_t n) {
  return AllocateOrThrow(n, kDefault);
}
void* operator new[](size_t n) {
  return AllocateOrThrow(n, kDefault);
}
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  return Allocate(n, kDefault);
}
void* operator new[](size_t n, const std::nothrow_t&) noexcept {
  return Allocate(n, kDefault);
}
void* operator new(size_t n, std::align_val_t a) {
  return AllocateOrThrow(n, static_cast<size_t>(a));
}
void* operator new[](size_t n, std::align_val_t a) {
  return AllocateOrThrow(n, static_cast<size_t>(a));
}
void* operator new(size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return Allocate(n, static_cast<size_t>(a));
}
void* operator new[](size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return Allocate(n, static_cast<size_t>(a));
}
void operator delete(void* p) noexcept {
  Release(p);
}
void operator delete[](void* p) noexcept {
  Release(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  Release(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  Release(p);
}
void operator delete(void* p, size_t) noexcept {
  Release(p);
}
void operator delete[](void* p, size_t) noexcept {
  Release(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  Release(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  Release(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  Release(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  Release(p);
}
void operator delete(void* p, size_t, std::align_val_t) noexcept {
  Release(p);
}
void operator delete[](void* p, size_t, std::align_val_t) noexcept {
  Release(p);
}

// ---- The sweep ---------------------------------------------------------------------------------

namespace {

enum class Mode { once, from_then_on };

// One entry point under test. prepare() resets the outputs to sentinels and the handles to their
// starting state (nothing in it is injected or tracked); call() makes the one lol call;
// snapshot() returns every output's and handle's bytes.
struct Case {
  std::string api;
  std::function<void()> prepare;
  std::function<int()> call;
  std::function<std::vector<uint8_t>()> snapshot;
};

struct Outcome {
  int64_t k;
  int status;
  std::string message;
  std::vector<uint8_t> state;
  bool injected;
};

// The call, counting what it allocates; with k >= 0 the k-th allocation fails (and with
// Mode::from_then_on every later one).
int TrackedCall(const Case& c, int64_t k, Mode mode) {
  persistent = mode == Mode::from_then_on;
  tracking = true;
  countdown = k;
  const int status = c.call();
  countdown = -1;
  tracking = false;
  return status;
}

std::vector<Outcome> SweepOnce(const Case& c, Mode mode) {
  std::vector<Outcome> outcomes;
  for (int64_t k = 0;; ++k) {
    if (k == 100000) {
      ADD_FAILURE() << c.api << ": the call still allocates after 100000 allocations";
      break;
    }
    c.prepare();
    const int64_t before = failures;
    const int status = TrackedCall(c, k, mode);
    const bool injected = failures != before;
    outcomes.push_back({k, status, lol_last_error(), c.snapshot(), injected});
    if (!injected) break;
  }
  return outcomes;
}

// expect_failure: the sweep ran before the pools were filled, so the call had to allocate. Once
// they are (steady state) a call may allocate nothing at all (tests/test_allocations.cpp), and
// then no failure can be injected.
void Check(const Case& c, Mode mode, const std::vector<Outcome>& outcomes,
           const std::vector<uint8_t>& untouched, const std::vector<uint8_t>& expected,
           bool expect_failure = true) {
  const char* name = mode == Mode::once ? "once" : "from then on";
  int out_of_memory = 0;
  for (const Outcome& o : outcomes) {
    SCOPED_TRACE(c.api + ": allocation " + std::to_string(o.k) + " fails (" + name + ")");
    if (o.status == LOL_OK) {
      EXPECT_TRUE(o.state == expected) << "succeeded with other results";
      continue;
    }
    EXPECT_TRUE(o.injected);
    EXPECT_EQ(o.status, LOL_ERR_OUT_OF_MEMORY) << o.message;
    EXPECT_EQ(o.message.rfind(c.api + ": ", 0), 0u) << o.message;
    EXPECT_TRUE(o.message.find("out of memory") != std::string::npos ||
                o.message.find("could not allocate") != std::string::npos)
        << o.message;
    EXPECT_TRUE(o.state == untouched) << "an output or handle changed: " << o.message;
    ++out_of_memory;
  }
  if (expect_failure) {
    EXPECT_GT(out_of_memory, 0) << c.api << ": no injected failure was reported";
  }
  EXPECT_FALSE(outcomes.back().injected);
}

void Sweep(const Case& c) {
  // The untouched state, and the first sweep before any successful call fills the pools.
  c.prepare();
  const std::vector<uint8_t> untouched = c.snapshot();
  // Memory that stays short first: the failure paths themselves must not need any.
  std::vector<std::vector<Outcome>> first;
  for (Mode mode : {Mode::from_then_on, Mode::once})
    first.push_back(SweepOnce(c, mode));
  c.prepare();
  ASSERT_EQ(TrackedCall(c, -1, Mode::once), LOL_OK) << lol_last_error();
  const std::vector<uint8_t> expected = c.snapshot();
  ASSERT_NE(expected, untouched) << "the call writes nothing: the test would show nothing";
  Check(c, Mode::from_then_on, first[0], untouched, expected);
  Check(c, Mode::once, first[1], untouched, expected, false);  // the first sweep filled the pools
  const int64_t live_after_first = live;

  for (Mode mode : {Mode::once, Mode::from_then_on})
    Check(c, mode, SweepOnce(c, mode), untouched, expected, false);
  c.prepare();
  ASSERT_EQ(TrackedCall(c, -1, Mode::once), LOL_OK) << lol_last_error();
  EXPECT_EQ(live.load(), live_after_first)
      << c.api << ": allocations made by lol calls and never freed";
}

// ---- Inputs ------------------------------------------------------------------------------------

constexpr uint32_t kSentinelBits = 0x7fc0dead;

float Sentinel() {
  float value;
  std::memcpy(&value, &kSentinelBits, sizeof value);
  return value;
}

template <class T>
void Append(std::vector<uint8_t>& bytes, const std::vector<T>& values) {
  const auto* p = reinterpret_cast<const uint8_t*>(values.data());
  bytes.insert(bytes.end(), p, p + values.size() * sizeof(T));
}

// Squares on a dark background, moved between the frames, so that every result is non-trivial.
struct Frames {
  Frames(int64_t b, int64_t c, int64_t h, int64_t w, int32_t layout)
      : shape{b, c, h, w, layout}, count(b * c * h * w) {
    prev.resize(static_cast<size_t>(count));
    next.resize(static_cast<size_t>(count));
    for (int64_t k = 0; k < count; ++k) {
      // Element k's (i, j) does not matter for this test; any pattern with edges does.
      const int64_t i = (k / w) % h, j = k % w;
      prev[k] = (i % 7 < 3 && j % 5 < 2) ? 0.9f : -0.9f;
      next[k] = ((i + 1) % 7 < 3 && (j + 2) % 5 < 2) ? 0.9f : -0.9f;
    }
    mask.assign(static_cast<size_t>(h * w), 1.0f);
    for (int64_t p = 0; p < h * w; p += 3)
      mask[p] = 0.5f;
  }
  lol_shape shape;
  int64_t count;
  std::vector<float> prev, next, mask;
};

lol_options Options(int32_t num_threads) {
  lol_options o;
  lol_options_default(&o);
  o.num_threads = num_threads;
  return o;
}

Case LossCase(int32_t layout, int32_t num_threads) {
  auto f = std::make_shared<Frames>(2, 3, 24, 40, layout);
  auto options = std::make_shared<lol_options>(Options(num_threads));
  auto out = std::make_shared<std::vector<float>>();
  const std::vector<int32_t> radius = {1, 9};  // the direct and the van Herk dilation
  const std::vector<float> sigma = {0.2f, 0.0f};
  return {"lol_loss", [=] { out->assign(static_cast<size_t>(1 + 2 + 2 + f->count), Sentinel()); },
          [=] {
            float* o = out->data();
            return lol_loss(options.get(), &f->shape, f->next.data(), f->prev.data(),
                            f->mask.data(), radius.data(), sigma.data(), o, o + 1, o + 3, o + 5);
          },
          [=] {
            std::vector<uint8_t> bytes;
            Append(bytes, *out);
            return bytes;
          }};
}

// An operator with one tensor output like its input.
Case TensorCase(const std::string& api, std::function<int(const Frames&, float*)> op,
                int32_t layout) {
  auto f = std::make_shared<Frames>(2, 3, 24, 40, layout);
  auto out = std::make_shared<std::vector<float>>();
  return {api, [=] { out->assign(static_cast<size_t>(f->count), Sentinel()); },
          [=] { return op(*f, out->data()); },
          [=] {
            std::vector<uint8_t> bytes;
            Append(bytes, *out);
            return bytes;
          }};
}

// ---- Handles -----------------------------------------------------------------------------------

struct Histograms {
  Histograms() = default;
  Histograms(const Histograms&) = delete;
  Histograms& operator=(const Histograms&) = delete;
  ~Histograms() {
    lol_radius_histogram_destroy(a);
    lol_radius_histogram_destroy(b);
    lol_radius_histogram_destroy(created);
  }
  lol_radius_histogram* a = nullptr;
  lol_radius_histogram* b = nullptr;
  lol_radius_histogram* created = nullptr;
  void Reset() {
    lol_radius_histogram_destroy(a);
    lol_radius_histogram_destroy(b);
    lol_radius_histogram_destroy(created);
    created = nullptr;
    const int32_t ra[] = {0, 1, 1, 4}, rb[] = {2, 3, 7, 7, 100, 1 << 20};
    ASSERT_EQ(lol_radius_histogram_create(&a), LOL_OK);
    ASSERT_EQ(lol_radius_histogram_create(&b), LOL_OK);
    ASSERT_EQ(lol_radius_histogram_add(a, ra, 4), LOL_OK);
    ASSERT_EQ(lol_radius_histogram_add(b, rb, 6), LOL_OK);
  }
  static void Describe(const lol_radius_histogram* h, std::vector<uint8_t>& bytes) {
    if (h == nullptr) {
      bytes.push_back(0xff);
      return;
    }
    std::vector<int64_t> values(1);
    EXPECT_EQ(lol_radius_histogram_total(h, &values[0]), LOL_OK);
    for (int k = 1; k <= 20; ++k) {
      int32_t r = -1;
      EXPECT_EQ(lol_radius_histogram_quantile(h, static_cast<float>(k) / 20.0f, &r), LOL_OK);
      values.push_back(r);
    }
    Append(bytes, values);
  }
  std::vector<uint8_t> Snapshot() const {
    std::vector<uint8_t> bytes;
    Describe(a, bytes);
    Describe(b, bytes);
    Describe(created, bytes);
    return bytes;
  }
};

constexpr int64_t kMaskH = 18, kMaskW = 22;

std::vector<uint8_t> Save(const lol_mask_estimator* e) {
  if (e == nullptr) return {0xff};
  size_t size = 0;
  EXPECT_EQ(lol_mask_estimator_save(e, nullptr, 0, &size), LOL_OK);
  std::vector<uint8_t> bytes(size);
  EXPECT_EQ(lol_mask_estimator_save(e, bytes.data(), size, &size), LOL_OK);
  return bytes;
}

struct Estimators {
  explicit Estimators(int32_t reference_radius) : frames(3, 2, kMaskH, kMaskW, LOL_LAYOUT_NCHW) {
    lol_mask_options_default(&options);
    options.reference_radius = reference_radius;
    options.min_count = 1;
  }
  Estimators(const Estimators&) = delete;
  Estimators& operator=(const Estimators&) = delete;
  ~Estimators() {
    lol_mask_estimator_destroy(a);
    lol_mask_estimator_destroy(b);
    lol_mask_estimator_destroy(created);
  }
  void Reset() {
    lol_mask_estimator_destroy(a);
    lol_mask_estimator_destroy(b);
    lol_mask_estimator_destroy(created);
    created = nullptr;
    ASSERT_EQ(lol_mask_estimator_create(&options, kMaskH, kMaskW, &a), LOL_OK);
    ASSERT_EQ(lol_mask_estimator_create(&options, kMaskH, kMaskW, &b), LOL_OK);
    ASSERT_EQ(
        lol_mask_estimator_add(b, nullptr, &frames.shape, frames.next.data(), frames.prev.data()),
        LOL_OK);
    saved_b = Save(b);
    mask.assign(kMaskH * kMaskW, Sentinel());
    reference = INT32_MIN;
  }
  std::vector<uint8_t> Snapshot() const {
    std::vector<uint8_t> bytes = Save(a);
    for (const lol_mask_estimator* e : {b, created}) {
      const std::vector<uint8_t> s = Save(e);
      bytes.insert(bytes.end(), s.begin(), s.end());
    }
    Append(bytes, mask);
    Append(bytes, std::vector<int32_t>{reference});
    return bytes;
  }
  lol_mask_options options;
  Frames frames;
  lol_mask_estimator* a = nullptr;
  lol_mask_estimator* b = nullptr;
  lol_mask_estimator* created = nullptr;
  std::vector<uint8_t> saved_b;
  std::vector<float> mask;
  int32_t reference = INT32_MIN;
};

Case EstimatorCase(const std::string& api, int32_t reference_radius,
                   std::function<int(Estimators&)> op) {
  auto e = std::make_shared<Estimators>(reference_radius);
  return {api, [=] { e->Reset(); }, [=] { return op(*e); }, [=] { return e->Snapshot(); }};
}

// ---- The tests: one entry point each ---------------------------------------------------------

TEST(OutOfMemory, Loss) {
  Sweep(LossCase(LOL_LAYOUT_NCHW, 1));
}
TEST(OutOfMemory, LossNhwc) {
  Sweep(LossCase(LOL_LAYOUT_NHWC, 1));
}
TEST(OutOfMemory, LossOnEveryCore) {
  // num_threads = 0: the first call makes the thread pool, and a pool thread that cannot be
  // started is done without.
  Sweep(LossCase(LOL_LAYOUT_NCHW, 0));
}
TEST(OutOfMemory, LossOnThreeThreads) {
  // More workers than the pool has threads on a 2-core machine: the call starts its own.
  Sweep(LossCase(LOL_LAYOUT_NHWC, 3));
}

TEST(OutOfMemory, Edges) {
  Sweep(TensorCase(
      "lol_edges",
      [](const Frames& f, float* out) {
        const lol_options o = Options(2);
        return lol_edges(&o, &f.shape, f.prev.data(), out);
      },
      LOL_LAYOUT_NHWC));
}
TEST(OutOfMemory, EdgesBackward) {
  Sweep(TensorCase(
      "lol_edges_backward",
      [](const Frames& f, float* out) {
        const lol_options o = Options(1);
        return lol_edges_backward(&o, &f.shape, f.prev.data(), f.next.data(), out);
      },
      LOL_LAYOUT_NCHW));
}
TEST(OutOfMemory, Dilate) {
  Sweep(TensorCase(
      "lol_dilate",
      [](const Frames& f, float* out) { return lol_dilate(&f.shape, f.prev.data(), 11, out); },
      LOL_LAYOUT_NHWC));
}
TEST(OutOfMemory, DilateBackward) {
  Sweep(TensorCase(
      "lol_dilate_backward",
      [](const Frames& f, float* out) {
        return lol_dilate_backward(&f.shape, f.prev.data(), 3, f.next.data(), out);
      },
      LOL_LAYOUT_NCHW));
}

TEST(OutOfMemory, LightConeRadius) {
  auto f = std::make_shared<Frames>(3, 2, 24, 40, LOL_LAYOUT_NHWC);
  auto radius = std::make_shared<std::vector<int32_t>>();
  Sweep({"lol_light_cone_radius", [=] { radius->assign(3, INT32_MIN); },
         [=] {
           lol_radius_options ro;
           lol_radius_options_default(&ro);
           ro.symmetric = 1;
           ro.quantile = 0.9f;
           const lol_options o = Options(2);
           return lol_light_cone_radius(&o, &ro, &f->shape, f->prev.data(), f->next.data(),
                                        f->mask.data(), radius->data());
         },
         [=] {
           std::vector<uint8_t> bytes;
           Append(bytes, *radius);
           return bytes;
         }});
}

TEST(OutOfMemory, RadiusHistogram) {
  auto h = std::make_shared<Histograms>();
  auto reset = [=] { h->Reset(); };
  auto snapshot = [=] { return h->Snapshot(); };
  Sweep({"lol_radius_histogram_create", reset,
         [=] { return lol_radius_histogram_create(&h->created); }, snapshot});
  const std::vector<int32_t> radii = {5, 6, 7, 8, 9, 10, 11, 1 << 30, 0};
  Sweep({"lol_radius_histogram_add", reset,
         [=] { return lol_radius_histogram_add(h->a, radii.data(), 9); }, snapshot});
  Sweep({"lol_radius_histogram_merge", reset,
         [=] { return lol_radius_histogram_merge(h->a, h->b); }, snapshot});
}

TEST(OutOfMemory, MaskEstimatorCreate) {
  Sweep(EstimatorCase("lol_mask_estimator_create", -1, [](Estimators& e) {
    return lol_mask_estimator_create(&e.options, kMaskH, kMaskW, &e.created);
  }));
}
TEST(OutOfMemory, MaskEstimatorAdd) {
  for (int32_t r_ref : {-1, 2}) {
    Sweep(EstimatorCase("lol_mask_estimator_add", r_ref, [](Estimators& e) {
      const lol_options o = Options(2);
      return lol_mask_estimator_add(e.a, &o, &e.frames.shape, e.frames.prev.data(),
                                    e.frames.next.data());
    }));
  }
}
TEST(OutOfMemory, MaskEstimatorMerge) {
  Sweep(EstimatorCase("lol_mask_estimator_merge", -1,
                      [](Estimators& e) { return lol_mask_estimator_merge(e.a, e.b); }));
}
TEST(OutOfMemory, MaskEstimatorSave) {
  auto bytes = std::make_shared<std::vector<uint8_t>>();
  auto e = std::make_shared<Estimators>(-1);
  Sweep({"lol_mask_estimator_save",
         [=] {
           e->Reset();
           bytes->assign(e->saved_b.size(), 0xab);
         },
         [=] {
           size_t size = 0;
           return lol_mask_estimator_save(e->b, bytes->data(), bytes->size(), &size);
         },
         [=] { return *bytes; }});
}
TEST(OutOfMemory, MaskEstimatorLoad) {
  Sweep(EstimatorCase("lol_mask_estimator_load", -1, [](Estimators& e) {
    return lol_mask_estimator_load(e.saved_b.data(), e.saved_b.size(), &e.created);
  }));
}
TEST(OutOfMemory, MaskEstimatorFinalize) {
  Sweep(EstimatorCase("lol_mask_estimator_finalize", -1, [](Estimators& e) {
    return lol_mask_estimator_finalize(e.b, e.mask.data(), &e.reference);
  }));
}

// ---- A real limit: the address space --------------------------------------------------------

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define LOL_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define LOL_TEST_SANITIZED 1
#endif
#endif

// In a child process whose address space is capped just above what it uses (RLIMIT_AS), the
// loss's workspace for a 2048 x 2048 plane cannot be mapped: LOL_ERR_OUT_OF_MEMORY, grad_pred
// untouched; a small call still succeeds after it.
TEST(OutOfMemory, AddressSpaceLimit) {
#ifdef LOL_TEST_SANITIZED
  GTEST_SKIP() << "a sanitizer's shadow memory needs more address space than any useful limit";
#else
  const Frames big(1, 1, 2048, 2048, LOL_LAYOUT_NCHW), small(1, 1, 32, 32, LOL_LAYOUT_NCHW);
  std::vector<float> grad(static_cast<size_t>(big.count), Sentinel());
  const int32_t radius = 4;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    long pages = 0;
    FILE* statm = std::fopen("/proc/self/statm", "r");
    if (statm == nullptr || std::fscanf(statm, "%ld", &pages) != 1) _exit(10);
    std::fclose(statm);
    const rlim_t used = static_cast<rlim_t>(pages) * static_cast<rlim_t>(sysconf(_SC_PAGESIZE));
    const rlimit limit = {used + (rlim_t{32} << 20), used + (rlim_t{32} << 20)};
    if (setrlimit(RLIMIT_AS, &limit) != 0) _exit(11);
    const lol_options o = Options(1);
    float loss = Sentinel();
    const int status = lol_loss(&o, &big.shape, big.next.data(), big.prev.data(), nullptr, &radius,
                                nullptr, &loss, nullptr, nullptr, grad.data());
    if (status != LOL_ERR_OUT_OF_MEMORY) _exit(12);
    if (std::strncmp(lol_last_error(), "lol_loss: could not allocate", 28) != 0) _exit(13);
    if (std::memcmp(&loss, &kSentinelBits, 4) != 0) _exit(14);
    for (float g : grad) {
      if (std::memcmp(&g, &kSentinelBits, 4) != 0) _exit(15);
    }
    std::vector<float> small_grad(static_cast<size_t>(small.count));
    if (lol_loss(&o, &small.shape, small.next.data(), small.prev.data(), nullptr, &radius, nullptr,
                 &loss, nullptr, nullptr, small_grad.data()) != LOL_OK) {
      _exit(16);
    }
    _exit(std::isfinite(loss) ? 0 : 17);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10-11: setup, 12: status, 13: message, 14-15: an output "
                                       "was written, 16-17: the small call failed";
#endif
}

}  // namespace
