// Shadow rays through the sparse octree (scene/visibility.h): a ray from a leaf is blocked when
// it enters another leaf before it leaves the occupied box or reaches its end. It starts
// `start_offset_cells` out along the leaf's normal (so the leaf's own surface does not shadow
// it) and steps half a cell at a time, which can miss a leaf only at a corner; through empty
// 8-leaf blocks it steps 4 leaves at a time, which can clip a block's corner.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "lightfield/octree.h"

namespace lumitree {

class ShadowRays {
 public:
  ShadowRays(const Octree& octree, std::span<const Eigen::Vector3f> leaf_position_m,
             double start_offset_cells, double step_cells);

  // Where leaf i's rays start: its position, start_offset_cells out along its unit normal.
  Eigen::Vector3d StartOf(size_t leaf, const Eigen::Vector3d& normal) const;
  // Whether the ray from `start_m` along unit `dir` meets a leaf other than `leaf` within
  // `limit_m` (infinity: until it leaves the occupied box).
  bool Blocked(size_t leaf, const Eigen::Vector3d& start_m, const Eigen::Vector3d& dir,
               double limit_m) const;

 private:
  // The occupancy of the 8 x 8 x 8 leaf cells of one coarse cell, a bit per cell.
  using BlockMask = std::array<uint64_t, 8>;
  static constexpr int32_t kEmpty = -1;

  // The mask of the coarse cell holding `cell`, or kEmpty if no leaf lies in it.
  int32_t BlockOf(const Eigen::Vector3i& cell) const;

  const Octree& octree_;
  std::span<const Eigen::Vector3f> position_m_;
  double voxel_m_, start_offset_cells_, step_cells_;
  Eigen::AlignedBox3d occupied_;
  // Empty-space skipping and the leaf lookup without a search of the keys: the occupied coarse
  // cells (8 leaves on a side, 3 levels up) and a bit for every leaf cell in them. A coarse cell
  // finds its mask through a dense table of the grid's coarse cells where that table is small
  // (`coarse_slot_`), and otherwise by a binary search of their sorted Morton keys (`coarse_`).
  int coarse_side_ = 1;
  std::vector<int32_t> coarse_slot_;
  std::vector<uint64_t> coarse_;
  std::vector<BlockMask> masks_;
};

}  // namespace lumitree
