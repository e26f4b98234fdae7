// ShadowRays against the march it replaces, written out plainly: at each step the point's key,
// the sorted coarse keys searched for its 8-leaf block, and the octree's own leaf search. The
// occupancy tables must change no answer, on a grid small enough for the dense table of coarse
// cells and on one too large for it (2^11 leaves a side), where the coarse keys are searched.
#include "scene/shadow_rays.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <vector>

namespace lumitree {
namespace {

bool ReferenceBlocked(const Octree& octree, const Eigen::AlignedBox3d& occupied, size_t leaf,
                      const Eigen::Vector3d& start_m, const Eigen::Vector3d& dir, double limit_m,
                      double step_cells) {
  std::vector<uint64_t> coarse;
  for (uint64_t k : octree.keys()) coarse.push_back(k >> 9);
  coarse.erase(std::unique(coarse.begin(), coarse.end()), coarse.end());
  const double voxel = octree.grid().voxel_m();
  for (double t = 0.0; t < limit_m;) {
    const Eigen::Vector3d x = start_m + t * dir;
    if (!occupied.contains(x)) return false;
    const auto key = octree.grid().KeyOf(x);
    if (!key || !std::binary_search(coarse.begin(), coarse.end(), *key >> 9)) {
      t += 4.0 * voxel;
      continue;
    }
    const auto hit = octree.FindLeaf(x);
    if (hit && *hit != leaf) return true;
    t += step_cells * voxel;
  }
  return false;
}

// Leaves in a few clumps of a grid 2^levels cells a side, at their cells' centres, and rays
// from them every way, some with an end and some without, some from inside their own leaf's
// cell; returns how many were blocked.
size_t ExpectSameAnswers(int levels, uint32_t seed) {
  std::mt19937 rng(seed);
  const double voxel = 0.01;
  const OctreeGrid grid(Eigen::Vector3d(-1.0, 2.0, 0.5), voxel, levels);
  const int side = 1 << levels;
  std::vector<uint64_t> keys;
  std::uniform_int_distribution<int> centre(0, side - 1), offset(-12, 12);
  for (int clump = 0; clump < 6; ++clump) {
    const Eigen::Vector3i c(centre(rng), centre(rng), centre(rng));
    for (int j = 0; j < 400; ++j) {
      const Eigen::Vector3i cell = (c + Eigen::Vector3i(offset(rng), offset(rng), offset(rng)))
                                       .cwiseMax(0)
                                       .cwiseMin(side - 1);
      keys.push_back(MortonEncode(cell.x(), cell.y(), cell.z()));
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  const Octree octree(grid, keys);
  std::vector<Eigen::Vector3f> position;
  for (uint64_t k : keys) position.push_back(grid.CellCentre(k).cast<float>());
  const ShadowRays rays(octree, position, 1.5, 0.5);
  Eigen::AlignedBox3d occupied;
  for (const auto& p : position) occupied.extend(p.cast<double>());
  occupied.extend(occupied.min() - Eigen::Vector3d::Constant(voxel));
  occupied.extend(occupied.max() + Eigen::Vector3d::Constant(voxel));
  std::normal_distribution<double> gauss;
  std::uniform_int_distribution<size_t> pick(0, keys.size() - 1);
  size_t blocked = 0;
  for (int r = 0; r < 3000; ++r) {
    const size_t leaf = pick(rng);
    const Eigen::Vector3d dir = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    // Every third ray starts inside its own leaf's cell, which must not block it.
    const Eigen::Vector3d start =
        r % 3 ? rays.StartOf(leaf, dir) : position[leaf].cast<double>() - 0.3 * voxel * dir;
    const double limit = r % 2 ? std::numeric_limits<double>::infinity() : 0.3 * (r % 7);
    const bool expected = ReferenceBlocked(octree, occupied, leaf, start, dir, limit, 0.5);
    EXPECT_EQ(rays.Blocked(leaf, start, dir, limit), expected) << "ray " << r;
    blocked += expected;
  }
  return blocked;
}

TEST(ShadowRays, DenseCoarseTableAnswersAsTheKeySearch) {
  // Both answers occur: 786 of the 3000 rays were blocked when this was written.
  const size_t blocked = ExpectSameAnswers(/*levels=*/7, 1);
  EXPECT_GT(blocked, 300u);
  EXPECT_LT(blocked, 2700u);
}

TEST(ShadowRays, SearchedCoarseKeysAnswerAsTheKeySearch) {
  const size_t blocked = ExpectSameAnswers(/*levels=*/11, 2);  // 699 blocked
  EXPECT_GT(blocked, 300u);
  EXPECT_LT(blocked, 2700u);
}

TEST(ShadowRays, AGridOfFewerThanEightCellsASideIsOneBlock) {
  const size_t blocked = ExpectSameAnswers(/*levels=*/2, 3);  // 1430 blocked
  EXPECT_GT(blocked, 300u);
  EXPECT_LT(blocked, 2700u);
}

}  // namespace
}  // namespace lumitree
