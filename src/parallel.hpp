// Work over (sample, channel) planes on a few threads. Each plane's result depends only on that
// plane, and every reduction over planes runs afterwards in plane order, so results are bitwise
// the same for every thread count.
#pragma once

#include <cstdint>
#include <type_traits>

namespace lol::detail {

// A non-owning reference to a callable (item, worker) -> void: unlike std::function it never
// allocates, so a call's steady state stays free of heap traffic. The callable must outlive it.
class PlaneBody {
 public:
  template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, PlaneBody>>>
  PlaneBody(F&& f) noexcept  // NOLINT: implicit, so that lambdas convert at the call
      : object_(const_cast<void*>(static_cast<const void*>(&f))),
        call_([](void* object, int64_t item, int worker) {
          (*static_cast<std::remove_reference_t<F>*>(object))(item, worker);
        }) {}
  void operator()(int64_t item, int worker) const { call_(object_, item, worker); }

 private:
  void* object_;
  void (*call_)(void*, int64_t, int);
};

// The CPUs this process may run on (its affinity mask; the online CPUs if that cannot be read),
// counted at the first call and kept for the process.
int available_cores() noexcept;

// The number of workers for `items` planes: num_threads (0 = available_cores()), at most `items`,
// >= 1.
int worker_count(int32_t num_threads, int64_t items) noexcept;

// Calls body(item, worker) for every item in [0, items), worker in [0, workers). The calling
// thread is worker 0; the others come from a pool of threads kept between calls (or are started
// for the call when another call holds the pool); if a thread cannot be had, the others take its
// share. body must not throw.
void parallel_for(int64_t items, int workers, PlaneBody body);

}  // namespace lol::detail
