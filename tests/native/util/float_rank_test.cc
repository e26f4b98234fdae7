#include "util/float_rank.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <vector>

namespace lumitree {
namespace {

float NthElement(std::vector<float> v, size_t rank) {
  std::nth_element(v.begin(), v.begin() + rank, v.end());
  return v[rank];
}

void ExpectSameAsNthElement(const std::vector<float>& v, int threads) {
  const auto value = [&](size_t i) { return v[i]; };
  for (size_t rank : {size_t{0}, v.size() / 2, v.size() - 1}) {
    EXPECT_EQ(FloatOfRank(v.size(), rank, value, threads), NthElement(v, rank))
        << "rank " << rank << " of " << v.size();
  }
}

TEST(FloatOfRank, OneValue) { ExpectSameAsNthElement({0.25f}, 2); }

TEST(FloatOfRank, RandomSpreadOverDecades) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> exponent(-30.0f, 30.0f);
  std::vector<float> v;
  for (int i = 0; i < 100001; ++i) v.push_back(std::exp2(exponent(rng)));
  for (int threads : {1, 2, 3}) ExpectSameAsNthElement(v, threads);
}

// Values that differ only in their low 16 bits: the second pass decides.
TEST(FloatOfRank, NeighbouringFloats) {
  std::vector<float> v;
  float x = 0.0187f;
  for (int i = 0; i < 5000; ++i, x = std::nextafter(x, 1.0f)) v.push_back(x);
  std::shuffle(v.begin(), v.end(), std::mt19937(1));
  ExpectSameAsNthElement(v, 2);
}

TEST(FloatOfRank, TiesZerosSubnormalsAndTheLargestFloat) {
  std::vector<float> v(999, 0.5f);
  v.insert(v.end(), 300, 0.0f);
  v.insert(v.end(), 300, std::numeric_limits<float>::denorm_min());
  v.insert(v.end(), 300, std::numeric_limits<float>::max());
  ExpectSameAsNthElement(v, 2);
}

}  // namespace
}  // namespace lumitree
