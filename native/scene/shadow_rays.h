// Shadow rays through the sparse octree (scene/visibility.h): a ray from a leaf is blocked when
// it enters another leaf before it leaves the occupied box or reaches its end. It starts
// `start_offset_cells` out along the leaf's normal (so the leaf's own surface does not shadow
// it) and steps half a cell at a time, which can miss a leaf only at a corner; through empty
// 8-leaf blocks it steps 4 leaves at a time, which can clip a block's corner.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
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
  bool CoarseOccupied(const Eigen::Vector3d& x) const;

  const Octree& octree_;
  std::span<const Eigen::Vector3f> position_m_;
  double voxel_m_, start_offset_cells_, step_cells_;
  Eigen::AlignedBox3d occupied_;
  // Empty-space skipping: the Morton keys of the occupied cells 8 leaves on a side (3 levels
  // up), sorted. Inside an empty one the ray may step 4 leaves at once.
  std::vector<uint64_t> coarse_;
};

}  // namespace lumitree
