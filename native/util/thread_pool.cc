#include "util/thread_pool.h"

#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace lumitree {
namespace {

// True on a pool thread, and on a caller while its tasks run: a loop started there runs inline.
thread_local bool in_pool_task = false;

// One job at a time: the task, how many workers take part, and a generation count that the
// threads wait on, so each job wakes them once.
class Pool {
 public:
  void Run(size_t workers, const std::function<void(size_t)>& task) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      while (threads_.size() + 1 < workers) {
        threads_.emplace_back([this, index = threads_.size() + 1] { Serve(index); });
      }
      task_ = &task;
      workers_ = workers;
      pending_ = workers - 1;
      ++generation_;
    }
    start_.notify_all();
    in_pool_task = true;
    task(0);
    in_pool_task = false;
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    task_ = nullptr;
  }

  // Held by the thread whose job is on the pool; another thread that finds it taken runs inline.
  std::mutex& job_mutex() { return job_mutex_; }

 private:
  void Serve(size_t index) {
    in_pool_task = true;
    size_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      start_.wait(lock, [&] { return generation_ != seen; });
      seen = generation_;
      if (index >= workers_) continue;
      const std::function<void(size_t)>* task = task_;
      lock.unlock();
      (*task)(index);
      lock.lock();
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::mutex job_mutex_;
  std::mutex mutex_;  // guards what follows
  std::condition_variable start_, done_;
  std::vector<std::thread> threads_;
  const std::function<void(size_t)>* task_ = nullptr;
  size_t workers_ = 0, pending_ = 0, generation_ = 0;
};

// Never destroyed: its threads wait until the process ends, and no static destructor can find
// it gone.
Pool& ThePool() {
  static Pool* pool = new Pool;
  return *pool;
}

void RunInline(size_t workers, const std::function<void(size_t)>& task) {
  for (size_t w = 0; w < workers; ++w) task(w);
}

}  // namespace

void RunOnThreadPool(size_t workers, const std::function<void(size_t)>& task) {
  if (workers <= 1 || in_pool_task) return RunInline(workers, task);
  Pool& pool = ThePool();
  std::unique_lock<std::mutex> job(pool.job_mutex(), std::try_to_lock);
  if (!job.owns_lock()) return RunInline(workers, task);
  pool.Run(workers, task);
}

}  // namespace lumitree
