// num_threads = 0 means the CPUs this process may run on (its affinity mask), counted at the
// first call. Its own executable: the count is kept for the process, so the mask must be set
// before any lol call.
#include <gtest/gtest.h>
#include <sched.h>

#include <cstdint>
#include <filesystem>
#include <vector>

#include <lol/lol.hpp>

namespace {

int64_t ThreadsOfThisProcess() {
  int64_t threads = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator("/proc/self/task"))
    ++threads;
  return threads;
}

TEST(Affinity, AllCoresMeansTheCpusThisProcessMayRunOn) {
  cpu_set_t mask;
  CPU_ZERO(&mask);
  ASSERT_EQ(sched_getaffinity(0, sizeof mask, &mask), 0);
  if (CPU_COUNT(&mask) < 2) GTEST_SKIP() << "one CPU: nothing to restrict";
  int first = 0;
  while (!CPU_ISSET(first, &mask))
    ++first;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(first, &one);
  ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
  const int64_t threads_before = ThreadsOfThisProcess();  // a sanitizer may run one of its own

  // Eight planes, all cores: on one CPU the call runs on the calling thread and starts no pool
  // (counting the online CPUs instead would start one thread per further CPU).
  const lol::Shape shape{2, 4, 33, 40, lol::Layout::nchw};
  std::vector<float> a(static_cast<size_t>(2 * 4 * 33 * 40));
  for (size_t i = 0; i < a.size(); ++i)
    a[i] = static_cast<float>((i * 7919) % 101) / 101.0f;
  std::vector<float> all_cores(a.size()), one_thread(a.size());
  lol::dilate(shape, a.data(), 3, all_cores.data(), 0);
  EXPECT_EQ(ThreadsOfThisProcess(), threads_before);
  lol::dilate(shape, a.data(), 3, one_thread.data(), 1);
  EXPECT_EQ(all_cores, one_thread);

  // An explicit count is taken as given (with no pool thread to spare, the call starts its own
  // and joins them before it returns).
  lol::dilate(shape, a.data(), 3, all_cores.data(), 2);
  EXPECT_EQ(all_cores, one_thread);
}

}  // namespace
