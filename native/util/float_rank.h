// The value of a given rank among many non-negative floats, found exactly without storing them:
// non-negative floats order as their bit patterns do, so two counting passes over 16 bits of the
// pattern each find it. Each pass walks the values once.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "util/check.h"
#include "util/parallel.h"

namespace lumitree {

// The element std::nth_element would place at `rank` among the values `for_each(visit)` visits:
// it calls visit(worker, value) for every value, from up to `workers` workers at once, each with
// its own index in [0, workers). Values must be non-negative (or +0.0) and not NaN; the caller
// clamps. Nothing if there are no more than `rank` values (a walk that stopped short).
template <typename ForEachValue>
std::optional<float> FloatOfRank(uint64_t rank, ForEachValue&& for_each, int workers) {
  uint32_t found = 0;  // the high 16 bits after the first pass, all 32 after the second
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::vector<uint64_t>> counts(workers, std::vector<uint64_t>(1 << 16, 0));
    for_each([&](int worker, float value) {
      const uint32_t bits = std::bit_cast<uint32_t>(value);
      if (pass == 0) {
        ++counts[worker][bits >> 16];
      } else if (bits >> 16 == found) {
        ++counts[worker][bits & 0xffff];
      }
    });
    for (uint32_t bin = 0;; ++bin) {
      if (bin == (1u << 16)) return std::nullopt;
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

// The same over value(0) ... value(n - 1), in parallel.
template <typename ValueOf>
float FloatOfRank(size_t n, uint64_t rank, ValueOf&& value, int threads) {
  LUMITREE_CHECK(rank < n);
  const auto for_each = [&](auto&& visit) {
    ParallelRanges(n, threads, [&](size_t begin, size_t end, int worker) {
      for (size_t i = begin; i < end; ++i) visit(worker, static_cast<float>(value(i)));
    });
  };
  return *FloatOfRank(rank, for_each, WorkerCount(n, threads));
}

}  // namespace lumitree
