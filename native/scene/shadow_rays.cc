#include "scene/shadow_rays.h"

#include <algorithm>

namespace lumitree {
namespace {

constexpr int kCoarseShift = 9;  // 3 levels x 3 bits
constexpr double kCoarseStepCells = 4.0;

}  // namespace

ShadowRays::ShadowRays(const Octree& octree, std::span<const Eigen::Vector3f> leaf_position_m,
                       double start_offset_cells, double step_cells)
    : octree_(octree),
      position_m_(leaf_position_m),
      voxel_m_(octree.grid().voxel_m()),
      start_offset_cells_(start_offset_cells),
      step_cells_(step_cells) {
  for (const auto& p : leaf_position_m) occupied_.extend(p.cast<double>());
  occupied_.extend(occupied_.min() - Eigen::Vector3d::Constant(voxel_m_));
  occupied_.extend(occupied_.max() + Eigen::Vector3d::Constant(voxel_m_));
  coarse_.reserve(octree.leaf_count());
  for (uint64_t k : octree.keys()) coarse_.push_back(k >> kCoarseShift);
  coarse_.erase(std::unique(coarse_.begin(), coarse_.end()), coarse_.end());  // keys are sorted
}

Eigen::Vector3d ShadowRays::StartOf(size_t leaf, const Eigen::Vector3d& normal) const {
  return position_m_[leaf].cast<double>() + start_offset_cells_ * voxel_m_ * normal;
}

bool ShadowRays::CoarseOccupied(const Eigen::Vector3d& x) const {
  auto key = octree_.grid().KeyOf(x);
  return key && std::binary_search(coarse_.begin(), coarse_.end(), *key >> kCoarseShift);
}

bool ShadowRays::Blocked(size_t leaf, const Eigen::Vector3d& start_m, const Eigen::Vector3d& dir,
                         double limit_m) const {
  for (double t = 0.0; t < limit_m;) {
    const Eigen::Vector3d x = start_m + t * dir;
    if (!occupied_.contains(x)) return false;
    if (!CoarseOccupied(x)) {
      t += kCoarseStepCells * voxel_m_;
      continue;
    }
    auto hit = octree_.FindLeaf(x);
    if (hit && *hit != leaf) return true;
    t += step_cells_ * voxel_m_;
  }
  return false;
}

}  // namespace lumitree
