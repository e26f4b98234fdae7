// Putting the samples into leaf order in place (native/README.md, "Samples"): the sort records
// and the permutation are the only memory this needs besides the samples themselves. A record is
// 8 bytes (the leaf key above the sample's index, in one word) when 3 bits per octree level and
// the index's bits fit 64, and 12 bytes (LeafKeyed) otherwise.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

#include "lightfield/sample.h"

namespace lumitree {

// A sample's place in the sort: its leaf's Morton key, in two halves so that the record packs
// into 12 bytes, and its index among the samples before the sort.
struct LeafKeyed {
  uint32_t key_hi, key_lo, place;

  uint64_t key() const { return uint64_t{key_hi} << 32 | key_lo; }
  // (key, place): places are unique, so this is a total order, and within a leaf it keeps the
  // samples' order before the sort, whatever algorithm sorts.
  bool operator<(const LeafKeyed& o) const {
    if (key_hi != o.key_hi) return key_hi < o.key_hi;
    if (key_lo != o.key_lo) return key_lo < o.key_lo;
    return place < o.place;
  }
};
static_assert(sizeof(LeafKeyed) == 12);

// Sorts in place, in parallel: std::nth_element splits the range into one part per worker, each
// part no greater than the next, and each part is then sorted on its own.
void SortLeafKeyed(std::vector<LeafKeyed>* keyed, int threads);

// Moves sample keyed[i].place to position i, in place, for sorted `keyed`. Uses up `keyed`: its
// keys are overwritten (take the leaf boundaries first).
void PermuteIntoKeyOrder(std::vector<LeafKeyed>* keyed, std::vector<LightFieldSample>* samples,
                         int threads);

// The 8-byte form: word = key << place_bits | place, so that sorting the words sorts by (key,
// place) as LeafKeyed's order does.
inline int PlaceBits(uint64_t samples) {
  return std::max(1, static_cast<int>(std::bit_width(samples)));
}
inline bool PackedRecordsFit(int key_bits, uint64_t samples) {
  return key_bits + PlaceBits(samples) <= 64;
}
void SortPacked(std::vector<uint64_t>* words, int threads);
// As PermuteIntoKeyOrder, for sorted words with `place_bits` of index; uses up `words`.
void PermuteIntoPackedOrder(std::vector<uint64_t>* words, int place_bits,
                            std::vector<LightFieldSample>* samples, int threads);

}  // namespace lumitree
