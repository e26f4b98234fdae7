#include "lightfield/leaf_order.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace lumitree {
namespace {

// Samples tagged with their index (as the view), keyed by few distinct keys so that most keys
// are shared and the order within a key is what is tested.
struct Case {
  std::vector<LeafKeyed> keyed;
  std::vector<LightFieldSample> samples;
};

Case RandomCase(size_t n, uint64_t distinct_keys, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<uint64_t> key(0, distinct_keys - 1);
  Case c;
  for (size_t i = 0; i < n; ++i) {
    // Spread over both halves of the key, so that key_hi decides as often as key_lo.
    const uint64_t k = key(rng) * 0x9E3779B97F4A7C15ull >> 1;
    c.keyed.push_back(
        {static_cast<uint32_t>(k >> 32), static_cast<uint32_t>(k), static_cast<uint32_t>(i)});
    c.samples.emplace_back(Eigen::Vector3f::Constant(float(i)), Eigen::Vector3f::UnitZ(),
                           static_cast<uint32_t>(i));
  }
  return c;
}

// What the build relies on: sorted by key, ties in their order before the sort, and the
// samples moved so that sample i is the one keyed[i] named; for any thread count.
void ExpectSortedAndPermuted(size_t n, uint64_t distinct_keys, int threads) {
  Case c = RandomCase(n, distinct_keys, 11);
  std::vector<LeafKeyed> reference = c.keyed;
  std::stable_sort(reference.begin(), reference.end(),
                   [](const LeafKeyed& a, const LeafKeyed& b) { return a.key() < b.key(); });
  SortLeafKeyed(&c.keyed, threads);
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(c.keyed[i].key(), reference[i].key()) << i;
    ASSERT_EQ(c.keyed[i].place, reference[i].place) << i;
  }
  PermuteIntoKeyOrder(&c.keyed, &c.samples, threads);
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(c.samples[i].view(), reference[i].place) << i;
    ASSERT_EQ(c.samples[i].rgb().x(), float(reference[i].place)) << i;
  }
}

TEST(LeafOrder, OneSample) { ExpectSortedAndPermuted(1, 1, 2); }

TEST(LeafOrder, FewerSamplesThanOneBucket) { ExpectSortedAndPermuted(1000, 37, 3); }

// 300 000 samples: 9 buckets of destinations, the last one short.
TEST(LeafOrder, ManyBucketsAndAnyThreadCount) {
  for (int threads : {1, 2, 3}) ExpectSortedAndPermuted(300000, 5000, threads);
}

TEST(LeafOrder, AllSamplesInOneLeaf) { ExpectSortedAndPermuted(70000, 1, 2); }

TEST(LeafOrder, AlreadyInOrder) {
  Case c = RandomCase(100000, 100000000, 5);
  std::sort(c.keyed.begin(), c.keyed.end());
  for (size_t i = 0; i < c.keyed.size(); ++i) c.keyed[i].place = static_cast<uint32_t>(i);
  PermuteIntoKeyOrder(&c.keyed, &c.samples, 2);
  for (size_t i = 0; i < c.samples.size(); ++i) ASSERT_EQ(c.samples[i].view(), i);
}

// The 8-byte records: keys of 30 bits above the index, the same order and moves as the wide
// ones; for any thread count.
TEST(LeafOrder, PackedRecordsSortAndMoveLikeWideOnes) {
  for (size_t n : {size_t{1}, size_t{1000}, size_t{300000}}) {
    for (int threads : {1, 2, 3}) {
      std::mt19937_64 rng(n + threads);
      std::uniform_int_distribution<uint64_t> key(0, (uint64_t{1} << 30) - 1);
      const int place_bits = PlaceBits(n);
      ASSERT_TRUE(PackedRecordsFit(30, n));
      std::vector<uint64_t> words;
      std::vector<std::pair<uint64_t, uint32_t>> reference;
      std::vector<LightFieldSample> samples;
      for (size_t i = 0; i < n; ++i) {
        // Few distinct keys, so that most are shared and the order within one is tested.
        const uint64_t k = key(rng) % 997 * 1000003;
        words.push_back(k << place_bits | i);
        reference.push_back({k, static_cast<uint32_t>(i)});
        samples.emplace_back(Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ(),
                             static_cast<uint32_t>(i));
      }
      std::stable_sort(reference.begin(), reference.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      SortPacked(&words, threads);
      for (size_t i = 0; i < n; ++i) ASSERT_EQ(words[i] >> place_bits, reference[i].first);
      PermuteIntoPackedOrder(&words, place_bits, &samples, threads);
      for (size_t i = 0; i < n; ++i) ASSERT_EQ(samples[i].view(), reference[i].second) << i;
    }
  }
}

TEST(LeafOrder, PackedRecordsFitOnlyWhenKeyAndIndexShareAWord) {
  EXPECT_TRUE(PackedRecordsFit(36, uint64_t{1} << 27));   // 1024^2 views: 12 levels, 134 M
  EXPECT_FALSE(PackedRecordsFit(42, uint64_t{1} << 28));  // 14 levels, 268 M samples
  EXPECT_EQ(PlaceBits(1), 1);
  EXPECT_EQ(PlaceBits(300000), 19);
}

}  // namespace
}  // namespace lumitree
