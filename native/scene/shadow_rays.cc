#include "scene/shadow_rays.h"

#include <algorithm>
#include <optional>

namespace lumitree {
namespace {

constexpr int kCoarseShift = 9;  // 3 levels x 3 bits
constexpr double kCoarseStepCells = 4.0;
// The dense table of coarse cells is used up to this many of them (8 MiB of slots: 128 coarse
// cells a side, a grid of 1024 leaves a side); beyond it, the sorted keys are searched.
constexpr int64_t kMaxDenseCoarseCells = int64_t{1} << 21;

int BitOf(const Eigen::Vector3i& cell) {
  return ((cell.z() & 7) * 8 + (cell.y() & 7)) * 8 + (cell.x() & 7);
}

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
  coarse_side_ = 1 << std::max(0, octree.grid().levels() - 3);
  const int64_t side = coarse_side_;
  const bool dense = side * side * side <= kMaxDenseCoarseCells;
  if (dense) coarse_slot_.assign(static_cast<size_t>(side * side * side), kEmpty);
  coarse_.reserve(octree.leaf_count() / 8 + 1);
  for (uint64_t key : octree.keys()) {  // sorted, so one coarse cell's leaves are consecutive
    const uint64_t coarse = key >> kCoarseShift;
    if (coarse_.empty() || coarse_.back() != coarse) {
      coarse_.push_back(coarse);
      masks_.push_back({});
      if (dense) {
        const Eigen::Vector3i c = MortonDecode(coarse);
        coarse_slot_[static_cast<size_t>((c.z() * side + c.y()) * side + c.x())] =
            static_cast<int32_t>(masks_.size() - 1);
      }
    }
    const int bit = BitOf(MortonDecode(key));
    masks_.back()[bit >> 6] |= uint64_t{1} << (bit & 63);
  }
  if (dense) coarse_ = {};
}

Eigen::Vector3d ShadowRays::StartOf(size_t leaf, const Eigen::Vector3d& normal) const {
  return position_m_[leaf].cast<double>() + start_offset_cells_ * voxel_m_ * normal;
}

int32_t ShadowRays::BlockOf(const Eigen::Vector3i& cell) const {
  const Eigen::Vector3i c = cell.array() / 8;  // cells are never negative
  if (!coarse_slot_.empty()) {
    const int64_t side = coarse_side_;
    return coarse_slot_[static_cast<size_t>((c.z() * side + c.y()) * side + c.x())];
  }
  const uint64_t key = MortonEncode(c.x(), c.y(), c.z());
  const auto it = std::lower_bound(coarse_.begin(), coarse_.end(), key);
  return it != coarse_.end() && *it == key ? static_cast<int32_t>(it - coarse_.begin()) : kEmpty;
}

bool ShadowRays::Blocked(size_t leaf, const Eigen::Vector3d& start_m, const Eigen::Vector3d& dir,
                         double limit_m) const {
  const Eigen::Vector3i own = MortonDecode(octree_.keys()[leaf]);
  for (double t = 0.0; t < limit_m;) {
    const Eigen::Vector3d x = start_m + t * dir;
    if (!occupied_.contains(x)) return false;
    const std::optional<Eigen::Vector3i> cell = octree_.grid().CellContaining(x);
    const int32_t block = cell ? BlockOf(*cell) : kEmpty;
    if (block == kEmpty) {
      t += kCoarseStepCells * voxel_m_;
      continue;
    }
    const int bit = BitOf(*cell);
    if (((masks_[block][bit >> 6] >> (bit & 63)) & 1u) && *cell != own) return true;
    t += step_cells_ * voxel_m_;
  }
  return false;
}

}  // namespace lumitree
