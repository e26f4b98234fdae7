#include "util/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <new>
#include <set>
#include <thread>
#include <vector>

namespace lumitree {
namespace {

// Every index is visited exactly once, by a worker in range, whatever the sizes; an empty range
// calls nothing.
TEST(ParallelChunks, VisitsEveryIndexOnceFromAWorkerInRange) {
  for (size_t n : {size_t{0}, size_t{1}, size_t{7}, size_t{1000}}) {
    for (size_t chunk : {size_t{0}, size_t{1}, size_t{3}, size_t{64}, size_t{5000}}) {
      for (int threads : {1, 2, 4}) {
        std::vector<std::atomic<int>> visits(n);
        const size_t chunks = (n + std::max<size_t>(1, chunk) - 1) / std::max<size_t>(1, chunk);
        const int workers = WorkerCount(chunks, threads);
        std::atomic<bool> worker_in_range{true};
        ParallelChunks(n, chunk, threads, [&](size_t begin, size_t end, int worker) {
          if (worker < 0 || worker >= workers || begin >= end) worker_in_range = false;
          for (size_t i = begin; i < end; ++i) ++visits[i];
        });
        EXPECT_TRUE(worker_in_range) << n << " " << chunk << " " << threads;
        for (size_t i = 0; i < n; ++i)
          ASSERT_EQ(visits[i].load(), 1) << n << " " << chunk << " " << i;
      }
    }
  }
}

// As with ParallelRanges, a worker's exception reaches the caller once every worker has ended.
TEST(ParallelChunks, AWorkersExceptionIsRethrownToTheCaller) {
  EXPECT_THROW(ParallelChunks(1000, 10, 3,
                              [](size_t begin, size_t, int) {
                                if (begin == 500) throw std::bad_alloc();
                              }),
               std::bad_alloc);
}

TEST(ParallelFor, VisitsEveryIndexOnce) {
  for (size_t n : {size_t{0}, size_t{1}, size_t{7}, size_t{33}, size_t{100000}}) {
    for (int threads : {1, 2, 4}) {
      std::vector<std::atomic<int>> visits(n);
      ParallelFor(n, threads, [&](size_t i) { ++visits[i]; });
      for (size_t i = 0; i < n; ++i)
        ASSERT_EQ(visits[i].load(), 1) << n << " " << threads << " " << i;
    }
  }
}

// The costly items lie together at the start, as the leaves with highlights do in octree order:
// a fixed range a worker would give them all to one thread, chunks share them. The second thread
// has the 64 ms the first half takes to start.
TEST(ParallelFor, CostlyItemsTogetherAreShared) {
  constexpr size_t kItems = 128;
  std::mutex m;
  std::set<std::thread::id> costly_workers;
  ParallelFor(kItems, 2, [&](size_t i) {
    if (i >= kItems / 2) return;
    {
      const std::lock_guard<std::mutex> lock(m);
      costly_workers.insert(std::this_thread::get_id());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  EXPECT_EQ(costly_workers.size(), 2u);
}

}  // namespace
}  // namespace lumitree
