// Wall time for stage timings (--timings, the benchmarks): seconds since a steady-clock instant.
#pragma once

#include <chrono>

namespace lumitree {

inline double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace lumitree
