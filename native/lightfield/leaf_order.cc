#include "lightfield/leaf_order.h"

#include <algorithm>

#include "util/check.h"
#include "util/parallel.h"

namespace lumitree {

void SortLeafKeyed(std::vector<LeafKeyed>* keyed, int threads) {
  const size_t parts = static_cast<size_t>(WorkerCount(keyed->size(), threads));
  std::vector<size_t> bound(parts + 1);
  for (size_t p = 0; p <= parts; ++p) bound[p] = keyed->size() * p / parts;
  for (size_t p = 1; p < parts; ++p) {
    std::nth_element(keyed->begin() + bound[p - 1], keyed->begin() + bound[p], keyed->end());
  }
  ParallelFor(parts, threads, [&](size_t p) {
    std::sort(keyed->begin() + bound[p], keyed->begin() + bound[p + 1]);
  });
}

// One walk along the permutation's cycles would miss the cache at every step (measured: 4x the
// time of the two passes below on 13 M samples), so it is done in two passes that stay local:
// the samples are first swapped into buckets of destinations (an American flag sort: one write
// head per bucket, each moving sequentially), then each bucket, small enough for the cache, is
// permuted on its own, in parallel. key_lo holds each sample's destination meanwhile.
void PermuteIntoKeyOrder(std::vector<LeafKeyed>* keyed, std::vector<LightFieldSample>* samples,
                         int threads) {
  std::vector<LeafKeyed>& k = *keyed;
  std::vector<LightFieldSample>& s = *samples;
  const size_t n = s.size();
  LUMITREE_CHECK(k.size() == n && n <= UINT32_MAX);
  // Distinct members of distinct records: no two workers write the same memory.
  ParallelFor(n, threads, [&](size_t i) { k[k[i].place].key_lo = static_cast<uint32_t>(i); });
  // Buckets of ~32 Ki samples (~1 MB), at most 2048 of them (one TLB entry per write head).
  const size_t buckets = std::clamp<size_t>(n >> 15, 1, 2048);
  const size_t width = (n + buckets - 1) / buckets;
  std::vector<size_t> head(buckets);
  for (size_t b = 0; b < buckets; ++b) head[b] = b * width;
  for (size_t b = 0; b < buckets; ++b) {
    const size_t end = std::min(n, (b + 1) * width);
    while (head[b] < end) {
      const size_t i = head[b];
      const size_t c = k[i].key_lo / width;
      if (c == b) {
        ++head[b];
        continue;
      }
      std::swap(s[i], s[head[c]]);
      std::swap(k[i].key_lo, k[head[c]].key_lo);
      ++head[c];
    }
  }
  ParallelFor(buckets, threads, [&](size_t b) {
    const size_t end = std::min(n, (b + 1) * width);
    for (size_t i = b * width; i < end; ++i) {
      while (k[i].key_lo != i) {
        const size_t to = k[i].key_lo;
        std::swap(s[i], s[to]);
        std::swap(k[i].key_lo, k[to].key_lo);
      }
    }
  });
}

}  // namespace lumitree
