#include "lightfield/leaf_order.h"

#include <algorithm>
#include <atomic>

#include "util/check.h"
#include "util/parallel.h"

namespace lumitree {

namespace {

// Sorts in place, in parallel: std::nth_element splits the range into one part per worker, each
// part no greater than the next, and each part is then sorted on its own.
template <typename Record>
void ParallelSort(std::vector<Record>* records, int threads) {
  const size_t parts = static_cast<size_t>(WorkerCount(records->size(), threads));
  std::vector<size_t> bound(parts + 1);
  for (size_t p = 0; p <= parts; ++p) bound[p] = records->size() * p / parts;
  for (size_t p = 1; p < parts; ++p) {
    std::nth_element(records->begin() + bound[p - 1], records->begin() + bound[p], records->end());
  }
  ParallelFor(parts, threads, [&](size_t p) {
    std::sort(records->begin() + bound[p], records->begin() + bound[p + 1]);
  });
}

// Moves each sample i to dest.get(i), in place (the passes below); dest.swap(i, j) swaps two
// destinations along with their samples.
template <typename Destinations>
void PermuteByDestinations(Destinations dest, std::vector<LightFieldSample>* samples, int threads) {
  std::vector<LightFieldSample>& s = *samples;
  const size_t n = s.size();
  // Buckets of ~32 Ki samples (~1 MB), at most 2048 of them (one TLB entry per write head).
  const size_t buckets = std::clamp<size_t>(n >> 15, 1, 2048);
  const size_t width = (n + buckets - 1) / buckets;
  std::vector<size_t> head(buckets);
  for (size_t b = 0; b < buckets; ++b) head[b] = b * width;
  for (size_t b = 0; b < buckets; ++b) {
    const size_t end = std::min(n, (b + 1) * width);
    while (head[b] < end) {
      const size_t i = head[b];
      const size_t c = dest.get(i) / width;
      if (c == b) {
        ++head[b];
        continue;
      }
      std::swap(s[i], s[head[c]]);
      dest.swap(i, head[c]);
      ++head[c];
    }
  }
  ParallelFor(buckets, threads, [&](size_t b) {
    const size_t end = std::min(n, (b + 1) * width);
    for (size_t i = b * width; i < end; ++i) {
      while (dest.get(i) != i) {
        const size_t to = dest.get(i);
        std::swap(s[i], s[to]);
        dest.swap(i, to);
      }
    }
  });
}

}  // namespace

void SortLeafKeyed(std::vector<LeafKeyed>* keyed, int threads) { ParallelSort(keyed, threads); }

void SortPacked(std::vector<uint64_t>* words, int threads) { ParallelSort(words, threads); }

// One walk along the permutation's cycles would miss the cache at every step (measured: 4x the
// time of the two passes on 13 M samples), so PermuteByDestinations makes two passes that stay
// local: the samples are first swapped into buckets of destinations (an American flag sort: one
// write head per bucket, each moving sequentially), then each bucket, small enough for the
// cache, is permuted on its own, in parallel.
void PermuteIntoKeyOrder(std::vector<LeafKeyed>* keyed, std::vector<LightFieldSample>* samples,
                         int threads) {
  std::vector<LeafKeyed>& k = *keyed;
  LUMITREE_CHECK(k.size() == samples->size() && k.size() <= UINT32_MAX);
  // key_lo holds each sample's destination from here on. Distinct members of distinct records:
  // no two workers write the same memory.
  ParallelFor(k.size(), threads,
              [&](size_t i) { k[k[i].place].key_lo = static_cast<uint32_t>(i); });
  struct {
    std::vector<LeafKeyed>& k;
    size_t get(size_t i) const { return k[i].key_lo; }
    void swap(size_t i, size_t j) const { std::swap(k[i].key_lo, k[j].key_lo); }
  } dest{k};
  PermuteByDestinations(dest, samples, threads);
}

void PermuteIntoPackedOrder(std::vector<uint64_t>* words, int place_bits,
                            std::vector<LightFieldSample>* samples, int threads) {
  std::vector<uint64_t>& w = *words;
  LUMITREE_CHECK(w.size() == samples->size() && w.size() <= UINT32_MAX && place_bits <= 32);
  // The low 32 bits keep the place, the high 32 receive each sample's destination. Workers read
  // other words' places while one sets their destinations, so both go through atomic_ref.
  const uint64_t place_mask = (uint64_t{1} << place_bits) - 1;
  ParallelFor(w.size(), threads, [&](size_t i) { w[i] &= place_mask; });
  ParallelFor(w.size(), threads, [&](size_t i) {
    const uint64_t place =
        std::atomic_ref<uint64_t>(w[i]).load(std::memory_order_relaxed) & 0xffffffffu;
    std::atomic_ref<uint64_t>(w[place]).fetch_or(uint64_t{i} << 32, std::memory_order_relaxed);
  });
  struct {
    std::vector<uint64_t>& w;
    size_t get(size_t i) const { return w[i] >> 32; }
    void swap(size_t i, size_t j) const { std::swap(w[i], w[j]); }
  } dest{w};
  PermuteByDestinations(dest, samples, threads);
}

}  // namespace lumitree
