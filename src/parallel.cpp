#include "parallel.hpp"

#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace lol::detail {

int available_cores() noexcept {
  // Counted once: glibc's get_nprocs, behind std::thread::hardware_concurrency, reads sysfs on
  // every call (12 us on the VMs measured, more than a small plane's whole dilation).
  static const int cores = [] {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
    const unsigned online = std::thread::hardware_concurrency();
    return online == 0 ? 1 : static_cast<int>(online);
  }();
  return cores;
}

int worker_count(int32_t num_threads, int64_t items) noexcept {
  int64_t workers = num_threads == 0 ? available_cores() : num_threads;
  if (workers > items) workers = items;
  return workers < 1 ? 1 : static_cast<int>(workers);
}

namespace {

// How long a pool thread keeps polling for the next job before it sleeps, and the caller for its
// helpers to finish. A loss call runs up to three jobs back to back (the finiteness scans, then
// the planes), and a sleeping thread takes about 8 us to wake on a VM: polling closes those gaps
// for the cost of a little idle CPU after each call.
constexpr auto kSpinBeforeSleep = std::chrono::microseconds(100);

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Polls `ready` for up to kSpinBeforeSleep; true as soon as it holds.
template <class Ready>
bool spin_until(Ready ready) {
  const auto deadline = std::chrono::steady_clock::now() + kSpinBeforeSleep;
  for (int polls = 0;; ++polls) {
    if (ready()) return true;
    cpu_relax();
    if ((polls & 63) == 63 && std::chrono::steady_clock::now() >= deadline) return ready();
  }
}

// One job: each item is done exactly once. The caller (worker 0) takes items from the front,
// 0, 1, 2, ..., and the helpers from the back, items - 1, items - 2, ...: each worker walks
// through adjacent planes, as one thread does, rather than every other plane, and a plane keeps
// its core from call to call. (Zen 3, the loss at (32, 3, 64, 64) on two threads: 0.92-1.0x of
// the time with one counter for all.) A claim counts first: at most `items` claims succeed, so
// the front's items 0 .. F - 1 and the back's items - B .. items - 1 never meet (F + B <= items),
// and once every worker has failed a claim, F + B = items.
struct Job {
  int64_t items = 0;
  const PlaneBody* body = nullptr;
  std::atomic<int64_t> claimed{0};
  std::atomic<int64_t> from_back{0};

  void work(int worker) {
    for (int64_t front = 0; claimed.fetch_add(1) < items;) {
      (*body)(worker == 0 ? front++ : items - 1 - from_back.fetch_add(1), worker);
    }
  }
};

// Threads kept between calls, so that a call costs a wake-up, not a thread start. One job at a
// time: a call that finds the pool busy (another thread's lol call) starts threads of its own.
class Pool {
 public:
  // Starts up to `threads` threads: if one cannot be started (no memory, a thread limit), the
  // pool keeps those that did, and calls that want more workers start their own or do without.
  explicit Pool(int threads) {
    try {
      threads_.reserve(static_cast<size_t>(threads));
      for (int t = 0; t < threads; ++t)
        threads_.emplace_back([this] { loop(); });
    } catch (...) {
    }
  }
  ~Pool() {
    {
      const std::lock_guard<std::mutex> guard(lock_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_)
      t.join();
  }
  int size() const { return static_cast<int>(threads_.size()); }

  // Runs the job on `helpers` pool threads and the caller; false if the pool is busy.
  bool run(Job& job, int helpers) {
    std::unique_lock<std::mutex> busy(use_, std::try_to_lock);
    if (!busy.owns_lock()) return false;
    {
      const std::lock_guard<std::mutex> guard(lock_);
      job_ = &job;
      wanted_ = helpers;
      joined_ = 0;
      running_ = 0;
      ++generation_;
    }
    wake_.notify_all();
    job.work(0);
    {
      // Every item is claimed once the caller runs out: late helpers need not join. Those that
      // did must leave before the job (on this stack) ends.
      const std::lock_guard<std::mutex> guard(lock_);
      wanted_ = 0;
    }
    spin_until([&] { return running_.load(std::memory_order_acquire) == 0; });
    std::unique_lock<std::mutex> guard(lock_);
    done_.wait(guard, [&] { return running_.load(std::memory_order_acquire) == 0; });
    job_ = nullptr;
    return true;
  }

 private:
  void loop() {
    uint64_t seen = 0;
    std::unique_lock<std::mutex> guard(lock_);
    for (;;) {
      auto ready = [&] { return stop_ || (generation_.load() != seen && wanted_ > 0); };
      if (!ready()) {
        guard.unlock();
        // Polled without the lock (only the generation); decided under it, below.
        spin_until([&] { return generation_.load(std::memory_order_acquire) != seen; });
        guard.lock();
      }
      wake_.wait(guard, ready);
      if (stop_) return;
      seen = generation_.load();
      --wanted_;
      running_.fetch_add(1);
      const int worker = ++joined_;  // 1 .. helpers: the job's per-worker buffers
      Job* job = job_;
      guard.unlock();
      job->work(worker);
      guard.lock();
      if (running_.fetch_sub(1) == 1) done_.notify_all();
    }
  }

  std::mutex use_;   // held by the one call using the pool
  std::mutex lock_;  // guards the fields below (written under it; the atomics also read without)
  std::condition_variable wake_, done_;
  Job* job_ = nullptr;
  int wanted_ = 0, joined_ = 0;
  std::atomic<int> running_{0};
  std::atomic<uint64_t> generation_{0};
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

// The process's pool, made on first use with one thread fewer than available_cores(). A forked
// child has none of its parent's threads: it makes its own (the parent's object is left alone).
Pool* pool() {
  static std::mutex creating;
  static Pool* instance = nullptr;
  static pid_t owner = 0;
  const std::lock_guard<std::mutex> guard(creating);
  if (instance == nullptr || owner != getpid()) {
    const int cores = available_cores();
    try {
      instance = new Pool(cores - 1);  // lives for the process
    } catch (...) {
      instance = nullptr;
      return nullptr;
    }
    owner = getpid();
  }
  return instance;
}

void run_on_new_threads(Job& job, int workers) {
  std::vector<std::thread> threads;
  try {
    threads.reserve(static_cast<size_t>(workers - 1));
    for (int worker = 1; worker < workers; ++worker) {
      threads.emplace_back([&job, worker] { job.work(worker); });
    }
  } catch (...) {
    // Fewer threads than asked for: the ones running, and this one, share all the items.
  }
  job.work(0);
  for (auto& thread : threads)
    thread.join();
}

}  // namespace

void parallel_for(int64_t items, int workers, PlaneBody body) {
  Job job;
  job.items = items;
  job.body = &body;
  if (workers <= 1 || items <= 1) {
    job.work(0);
    return;
  }
  Pool* p = pool();
  if (p != nullptr && workers - 1 <= p->size() && p->run(job, workers - 1)) return;
  run_on_new_threads(job, workers);
}

}  // namespace lol::detail
