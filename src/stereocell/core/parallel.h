// A minimal parallel-for over an index range on std::thread.
//
// Work items are handed out one at a time from an atomic counter, so uneven
// items (a chessboard search that fails slowly) balance across threads. The
// first exception thrown by `fn` is rethrown on the calling thread after all
// threads finish.
#pragma once

#include <cstddef>
#include <functional>

namespace stereocell {

// Number of worker threads used by default: the hardware concurrency, at
// least 1.
int DefaultThreadCount();

// Calls fn(i) for every i in [0, n) on up to `num_threads` threads
// (0 = DefaultThreadCount()).
void ParallelFor(std::size_t n,
                 const std::function<void(std::size_t)>& fn,
                 int num_threads = 0);

}  // namespace stereocell
