// Work over (sample, channel) planes on a few threads. Each plane's result depends only on that
// plane, and every reduction over planes runs afterwards in plane order, so results are bitwise
// the same for every thread count.
#pragma once

#include <cstdint>
#include <functional>

namespace lol::detail {

// The number of workers for `items` planes: num_threads (0 = all cores), at most `items`, >= 1.
int worker_count(int32_t num_threads, int64_t items) noexcept;

// Calls body(item, worker) for every item in [0, items), worker in [0, workers). The calling
// thread is worker 0; the others come from a pool of threads kept between calls (or are started
// for the call when another call holds the pool); if a thread cannot be had, the others take its
// share. body must not throw.
void parallel_for(int64_t items, int workers, const std::function<void(int64_t, int)>& body);

}  // namespace lol::detail
