#include "util/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace lumitree {
namespace {

// Each worker index runs once, worker 0 on the calling thread and the others elsewhere, job after
// job (the pool's threads are reused, not restarted).
TEST(ThreadPool, EachWorkerOnceWithWorkerZeroOnTheCaller) {
  for (int job = 0; job < 200; ++job) {
    const size_t workers = 1 + job % 4;
    std::vector<std::atomic<int>> calls(workers);
    std::vector<std::thread::id> thread_of(workers);
    RunOnThreadPool(workers, [&](size_t w) {
      ++calls[w];
      thread_of[w] = std::this_thread::get_id();
    });
    for (size_t w = 0; w < workers; ++w) ASSERT_EQ(calls[w].load(), 1) << job << " " << w;
    EXPECT_EQ(thread_of[0], std::this_thread::get_id());
    const std::set<std::thread::id> distinct(thread_of.begin(), thread_of.end());
    EXPECT_EQ(distinct.size(), workers) << job;
  }
}

// A job started inside a task runs inline, in worker order, on that task's thread; it neither
// waits for the pool it is on nor changes the indices its tasks see.
TEST(ThreadPool, ANestedJobRunsInlineInWorkerOrder) {
  std::mutex m;
  std::vector<std::vector<size_t>> inner_order(3);
  std::vector<bool> inner_on_own_thread(3, true);
  RunOnThreadPool(3, [&](size_t outer) {
    const std::thread::id self = std::this_thread::get_id();
    RunOnThreadPool(4, [&](size_t inner) {
      const std::lock_guard<std::mutex> lock(m);
      inner_order[outer].push_back(inner);
      if (std::this_thread::get_id() != self) inner_on_own_thread[outer] = false;
    });
  });
  for (size_t outer = 0; outer < 3; ++outer) {
    EXPECT_EQ(inner_order[outer], (std::vector<size_t>{0, 1, 2, 3})) << outer;
    EXPECT_TRUE(inner_on_own_thread[outer]) << outer;
  }
}

// Two threads that start jobs at once both finish, with every index of each run once: the one
// that finds the pool taken runs its own inline.
TEST(ThreadPool, JobsFromTwoThreadsAtOnceBothComplete) {
  std::atomic<int> total{0};
  const auto jobs = [&] {
    for (int job = 0; job < 500; ++job) RunOnThreadPool(3, [&](size_t w) { total += 1 + w; });
  };
  std::thread a(jobs), b(jobs);
  a.join();
  b.join();
  EXPECT_EQ(total.load(), 2 * 500 * (1 + 2 + 3));
}

}  // namespace
}  // namespace lumitree
