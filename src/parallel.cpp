#include "parallel.hpp"

#include <atomic>
#include <thread>
#include <vector>

namespace lol::detail {

int worker_count(int32_t num_threads, int64_t items) noexcept {
  int64_t workers = num_threads;
  if (workers == 0) {
    const unsigned cores = std::thread::hardware_concurrency();
    workers = cores == 0 ? 1 : static_cast<int64_t>(cores);
  }
  if (workers > items) workers = items;
  return workers < 1 ? 1 : static_cast<int>(workers);
}

void parallel_for(int64_t items, int workers, const std::function<void(int64_t, int)>& body) {
  std::atomic<int64_t> next{0};
  auto work = [&](int worker) {
    for (int64_t item = next.fetch_add(1); item < items; item = next.fetch_add(1)) {
      body(item, worker);
    }
  };
  std::vector<std::thread> threads;
  if (workers > 1) {
    try {
      threads.reserve(static_cast<size_t>(workers - 1));
      for (int worker = 1; worker < workers; ++worker)
        threads.emplace_back(work, worker);
    } catch (...) {
      // Fewer threads than asked for: the ones running, and this one, share all the items.
    }
  }
  work(0);
  for (auto& thread : threads)
    thread.join();
}

}  // namespace lol::detail
