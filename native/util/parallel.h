// Parallel loops. ParallelRanges is static: each worker gets a fixed contiguous range, so
// per-worker results merged in worker order are identical for a given thread count.
// ParallelChunks, and ParallelFor on it, hand chunks to whichever worker is free, for results
// that do not depend on which worker took which chunk, such as per-index slots.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

#include "util/thread_pool.h"

namespace lumitree {

// 0 means every core.
inline int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

// Calls fn(begin, end, worker) on [0, n) split into `threads` contiguous ranges, on the pool's
// threads (util/thread_pool.h). An exception thrown by a worker (bad_alloc, a failed check) is
// rethrown here once every worker has ended, the first worker's first, instead of ending the
// process in std::terminate.
template <typename Fn>
void ParallelRanges(size_t n, int threads, Fn&& fn) {
  const size_t workers = std::max<size_t>(1, std::min<size_t>(ResolveThreads(threads), n));
  if (workers == 1) {
    fn(size_t{0}, n, 0);
    return;
  }
  std::vector<std::exception_ptr> failure(workers);
  RunOnThreadPool(workers, [&fn, &failure, n, workers](size_t w) {
    try {
      fn(n * w / workers, n * (w + 1) / workers, static_cast<int>(w));
    } catch (...) {
      failure[w] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : failure) {
    if (e) std::rethrow_exception(e);
  }
}

// Number of workers ParallelRanges will use for n items.
inline int WorkerCount(size_t n, int threads) {
  return static_cast<int>(std::max<size_t>(1, std::min<size_t>(ResolveThreads(threads), n)));
}

// Calls fn(begin, end, worker) on [0, n) cut into chunks of `chunk` items, each taken by the next
// free worker (worker < WorkerCount(ceil(n / chunk), threads)). A static split waits for its
// slowest range; this keeps every core busy when the cost varies along the range, or when the
// cores themselves run at different speeds (a shared machine). Which worker takes which chunk
// varies from run to run: use it only where that cannot change the result, such as per-index
// slots, or per-worker results merged by a rule that does not depend on their order.
template <typename Fn>
void ParallelChunks(size_t n, size_t chunk, int threads, Fn&& fn) {
  chunk = std::max<size_t>(1, chunk);
  const size_t chunks = (n + chunk - 1) / chunk;
  std::atomic<size_t> next{0};
  const size_t workers = static_cast<size_t>(WorkerCount(chunks, threads));
  ParallelRanges(workers, threads, [&](size_t w0, size_t w1, int) {
    for (size_t w = w0; w < w1; ++w) {
      for (size_t c = next.fetch_add(1); c < chunks; c = next.fetch_add(1)) {
        fn(c * chunk, std::min(n, (c + 1) * chunk), static_cast<int>(w));
      }
    }
  });
}

// Calls fn(i) for every i in [0, n), for results written to per-index slots: in kChunksPerWorker
// chunks a worker, each taken by the next free worker (ParallelChunks), so that a range whose
// items cost more (the leaves with a highlight, the glossy materials) or a slower core does not
// hold the others up.
inline constexpr size_t kChunksPerWorker = 16;

// The chunk of the loops over leaves that keep a scratch buffer per chunk (the per-point fit, the
// colour terms, the surfels): small enough to even out the leaves with highlights, which lie
// together in octree order, and large enough that the buffer is reused.
inline constexpr size_t kLeavesPerChunk = 256;

template <typename Fn>
void ParallelFor(size_t n, int threads, Fn&& fn) {
  const size_t workers = static_cast<size_t>(WorkerCount(n, threads));
  const size_t chunk = std::max<size_t>(1, n / (workers * kChunksPerWorker));
  ParallelChunks(n, chunk, threads, [&fn](size_t begin, size_t end, int) {
    for (size_t i = begin; i < end; ++i) fn(i);
  });
}

}  // namespace lumitree
