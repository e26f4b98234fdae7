#include "lightfield/octree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <optional>
#include <random>

namespace lumitree {
namespace {

TEST(Morton, RoundTripsAndInterleaves) {
  EXPECT_EQ(MortonEncode(1, 0, 0), 1u);
  EXPECT_EQ(MortonEncode(0, 1, 0), 2u);
  EXPECT_EQ(MortonEncode(0, 0, 1), 4u);
  EXPECT_EQ(MortonEncode(1, 1, 1) << 3, MortonEncode(2, 2, 2));  // a child is its parent << 3
  std::mt19937 rng(1);
  std::uniform_int_distribution<uint32_t> u(0, (1u << 21) - 1);
  for (int i = 0; i < 1000; ++i) {
    const uint32_t x = u(rng), y = u(rng), z = u(rng);
    EXPECT_EQ(MortonDecode(MortonEncode(x, y, z)), Eigen::Vector3i(x, y, z));
  }
}

TEST(OctreeGrid, PointsOnCellFacesGoToTheUpperCell) {
  const OctreeGrid grid(Eigen::Vector3d(0, 0, 0), 0.5, 2);  // 4 cells per axis: [0, 2)
  // x = 1 is the face between cells 1 and 2 along x; the largest double below it is in cell 1.
  EXPECT_EQ(grid.CellOf(*grid.KeyOf({1.0, 0.0, 0.0})), Eigen::Vector3i(2, 0, 0));
  EXPECT_EQ(grid.CellOf(*grid.KeyOf({std::nextafter(1.0, 0.0), 0.0, 0.0})),
            Eigen::Vector3i(1, 0, 0));
  EXPECT_EQ(grid.CellOf(*grid.KeyOf({0.5, 1.5, std::nextafter(1.5, 0.0)})),
            Eigen::Vector3i(1, 3, 2));
  // The lower corner is inside, the upper faces are outside, NaN is outside.
  EXPECT_TRUE(grid.KeyOf({0.0, 0.0, 0.0}).has_value());
  EXPECT_FALSE(grid.KeyOf({2.0, 0.5, 0.5}).has_value());
  EXPECT_FALSE(grid.KeyOf({0.5, std::nextafter(0.0, -1.0), 0.5}).has_value());
  EXPECT_FALSE(grid.KeyOf({std::nan(""), 0.0, 0.0}).has_value());
  // Cell boxes contain their centre and tile the grid.
  const uint64_t key = *grid.KeyOf({0.3, 1.2, 1.9});
  EXPECT_TRUE(grid.CellBox(key).contains(grid.CellCentre(key)));
  EXPECT_TRUE(grid.CellBox(key).contains(Eigen::Vector3d(0.3, 1.2, 1.9)));
}

TEST(OctreeGrid, CoveringIncludesTheUpperBound) {
  Eigen::AlignedBox3d box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.0, 0.5, 0.25));
  auto grid = OctreeGrid::Covering(box, 0.25);
  ASSERT_TRUE(grid.ok());
  EXPECT_EQ(grid->levels(), 3);  // 1.0 / 0.25 = 4 cells + the face at 1.0 -> 8 = 2^3
  EXPECT_TRUE(grid->KeyOf(box.max()).has_value());
  EXPECT_FALSE(OctreeGrid::Covering(box, 1e-9).ok());  // > 2^21 cells per axis
  EXPECT_FALSE(OctreeGrid::Covering(box, 0.0).ok());
}

TEST(Octree, FindsExactlyTheInsertedLeaves) {
  const OctreeGrid grid(Eigen::Vector3d::Zero(), 1.0, 3);
  std::vector<uint64_t> keys = {*grid.KeyOf({0.5, 0.5, 0.5}), *grid.KeyOf({7.0, 7.0, 7.0}),
                                *grid.KeyOf({1.0, 0.0, 0.0})};
  std::sort(keys.begin(), keys.end());
  const Octree tree(grid, keys);
  EXPECT_EQ(tree.leaf_count(), 3u);
  EXPECT_TRUE(tree.FindLeaf({0.99, 0.0, 0.0}).has_value());
  EXPECT_TRUE(tree.FindLeaf({1.0, 0.0, 0.0}).has_value());  // boundary: the upper cell (1,0,0)
  EXPECT_FALSE(tree.FindLeaf({2.0, 0.0, 0.0}).has_value());
  EXPECT_FALSE(tree.FindLeaf({8.0, 0.0, 0.0}).has_value());
  // Nodes: 3 leaves; level 1 parents: (0,0,0) shared by two, (3,3,3) -> 2; level 2: 2; root: 1.
  EXPECT_EQ(tree.NodeCount(), 3u + 2u + 2u + 1u);
}

// The search from a hint finds what the search of every key finds, for every hint: keys present
// and absent, below the first key, past the last, and trees of one and two leaves.
TEST(Octree, TheSearchFromAHintFindsWhatTheFullSearchFinds) {
  const OctreeGrid grid(Eigen::Vector3d::Zero(), 1.0, 6);
  std::mt19937 rng(7);
  for (const size_t leaves : {1, 2, 3, 50, 1000}) {
    std::uniform_int_distribution<uint64_t> any_key(0, (uint64_t{1} << 18) - 1);
    std::vector<uint64_t> keys;
    while (keys.size() < leaves) {
      keys.push_back(any_key(rng));
      std::sort(keys.begin(), keys.end());
      keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    }
    const Octree tree(grid, keys);
    std::vector<uint64_t> queries(keys.begin(), keys.end());
    for (int q = 0; q < 200; ++q) queries.push_back(any_key(rng));
    queries.push_back(0);
    queries.push_back(keys.front() + 1);
    queries.push_back(keys.back() + 1);
    queries.push_back(~uint64_t{0});
    for (const uint64_t key : queries) {
      const std::optional<size_t> want = tree.FindKey(key);
      for (size_t hint = 0; hint < leaves; hint += std::max<size_t>(1, leaves / 37)) {
        ASSERT_EQ(tree.FindKeyNear(key, hint), want) << leaves << " leaves, key " << key;
      }
      ASSERT_EQ(tree.FindKeyNear(key, leaves + 5), want);  // a hint past the end
    }
  }
}

// The neighbour walk hands on exactly the leaves within the radius, each once, in the order it
// promises (z outermost, x innermost), with their offsets: against a map from cell to leaf, on a
// dense cluster, a sparse one and a tree's edges, for the block walk (radius 1, 2) and the
// per-cell search (radius 3).
TEST(Octree, TheNeighbourWalkFindsEveryLeafWithinTheRadiusInOrder) {
  const OctreeGrid grid(Eigen::Vector3d::Zero(), 1.0, 4);  // 16 cells a side
  std::mt19937 rng(3);
  for (const double fill : {0.9, 0.2}) {
    std::bernoulli_distribution occupied(fill);
    std::vector<uint64_t> keys;
    for (uint32_t z = 0; z < 16; ++z)
      for (uint32_t y = 0; y < 16; ++y)
        for (uint32_t x = 0; x < 16; ++x)
          if (occupied(rng)) keys.push_back(MortonEncode(x, y, z));
    std::sort(keys.begin(), keys.end());
    const Octree tree(grid, keys);
    std::map<uint64_t, size_t> leaf_of;
    for (size_t j = 0; j < keys.size(); ++j) leaf_of[keys[j]] = j;
    for (const int r : {1, 2, 3}) {
      for (size_t i = 0; i < tree.leaf_count(); i += 7) {
        const Eigen::Vector3i cell = MortonDecode(keys[i]);
        std::vector<std::pair<size_t, Eigen::Vector3i>> want, got;
        for (int dz = -r; dz <= r; ++dz)
          for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) {
              const Eigen::Vector3i c = cell + Eigen::Vector3i(dx, dy, dz);
              if ((c.array() < 0).any() || (c.array() > 15).any()) continue;
              const auto it = leaf_of.find(MortonEncode(c.x(), c.y(), c.z()));
              if (it != leaf_of.end()) want.push_back({it->second, Eigen::Vector3i(dx, dy, dz)});
            }
        tree.ForEachNeighbour(i, r, [&](size_t j, const Eigen::Vector3i& offset) {
          got.push_back({j, offset});
        });
        ASSERT_EQ(got, want) << "fill " << fill << ", radius " << r << ", leaf " << i;
      }
    }
  }
}

}  // namespace
}  // namespace lumitree
