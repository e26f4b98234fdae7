// The value of a given rank among many non-negative floats, found exactly without storing them:
// non-negative floats order as their bit patterns do, so two counting passes over 16 bits of the
// pattern each find it. Each pass calls `value(i)` once for every i, in parallel.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "util/check.h"
#include "util/parallel.h"

namespace lumitree {

// The element std::nth_element would place at `rank` among value(0) ... value(n - 1). Values
// must be non-negative (or +0.0) and not NaN; the caller clamps.
template <typename ValueOf>
float FloatOfRank(size_t n, size_t rank, ValueOf&& value, int threads) {
  LUMITREE_CHECK(rank < n);
  uint32_t found = 0;  // the high 16 bits after the first pass, all 32 after the second
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::vector<uint64_t>> counts(WorkerCount(n, threads),
                                              std::vector<uint64_t>(1 << 16, 0));
    ParallelRanges(n, threads, [&](size_t begin, size_t end, int worker) {
      std::vector<uint64_t>& c = counts[worker];
      for (size_t i = begin; i < end; ++i) {
        const uint32_t bits = std::bit_cast<uint32_t>(static_cast<float>(value(i)));
        if (pass == 0) {
          ++c[bits >> 16];
        } else if (bits >> 16 == found) {
          ++c[bits & 0xffff];
        }
      }
    });
    for (uint32_t bin = 0;; ++bin) {
      LUMITREE_CHECK(bin < (1u << 16));
      uint64_t in_bin = 0;
      for (const auto& c : counts) in_bin += c[bin];
      if (rank < in_bin) {
        found = pass == 0 ? bin : (found << 16 | bin);
        break;
      }
      rank -= in_bin;
    }
  }
  return std::bit_cast<float>(found);
}

}  // namespace lumitree
