// The threads that the parallel loops (util/parallel.h) run on. They are started on first use and
// kept until the process ends, so that a loop costs a wake-up instead of starting and joining a
// thread per worker (native/README.md, "Threads").
#pragma once

#include <cstddef>
#include <functional>

namespace lumitree {

// Calls task(w) for every w in [0, workers) and returns once all calls have returned. Worker 0
// runs on the calling thread, the others on pool threads. A call made from inside a task, or
// while another thread's call holds the pool, runs its tasks one after another on the calling
// thread, in worker order, so nesting never waits on itself and a task sees the same worker
// index either way. `task` must not throw (ParallelRanges catches for it).
void RunOnThreadPool(size_t workers, const std::function<void(size_t)>& task);

}  // namespace lumitree
