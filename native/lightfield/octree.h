// The sparse octree of the thesis (§2.2, fig. 2.1) stored as a linear octree: its leaves' Morton
// (Z-order) keys, sorted. A leaf is a cube of edge `voxel_m`; the node `levels` above a leaf is
// the key shifted right by 3 * levels, so parents, siblings and the traversal order of a pointer
// octree are all implicit, at 8 bytes per leaf and no per-node pointers.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "util/status.h"

namespace lumitree {

// The cubic grid the octree subdivides: 2^levels cells per axis from `origin_m`.
class OctreeGrid {
 public:
  static constexpr int kMaxLevels = 21;  // 3 * 21 = 63 bits of Morton key

  // The smallest power-of-two grid of cells of edge `voxel_m` that covers `bounds`.
  static Result<OctreeGrid> Covering(const Eigen::AlignedBox3d& bounds, double voxel_m);
  OctreeGrid(const Eigen::Vector3d& origin_m, double voxel_m, int levels);

  // Key of the leaf containing the point. A point on a face between two cells belongs to the
  // cell above it (floor); points outside [origin, origin + edge) have no key.
  std::optional<uint64_t> KeyOf(const Eigen::Vector3d& point_m) const;
  Eigen::Vector3i CellOf(uint64_t key) const;
  Eigen::Vector3d CellCentre(uint64_t key) const;
  Eigen::AlignedBox3d CellBox(uint64_t key) const;

  const Eigen::Vector3d& origin_m() const { return origin_m_; }
  double voxel_m() const { return voxel_m_; }
  int levels() const { return levels_; }

 private:
  Eigen::Vector3d origin_m_;
  double voxel_m_;
  int levels_;
};

uint64_t MortonEncode(uint32_t x, uint32_t y, uint32_t z);  // 21 bits per axis
Eigen::Vector3i MortonDecode(uint64_t key);

class Octree {
 public:
  Octree(OctreeGrid grid, std::vector<uint64_t> sorted_unique_keys);

  size_t leaf_count() const { return keys_.size(); }
  const std::vector<uint64_t>& keys() const { return keys_; }
  const OctreeGrid& grid() const { return grid_; }
  // Index of the leaf containing the point, if that leaf exists.
  std::optional<size_t> FindLeaf(const Eigen::Vector3d& point_m) const;
  std::optional<size_t> FindKey(uint64_t key) const;
  // The same, searching outwards from leaf `hint` (galloping, then a binary search): a
  // neighbour's key lies near its leaf's in Morton order, so the search stays within a few
  // cache lines of the hint, where a search of every key would start at the middle each time.
  std::optional<size_t> FindKeyNear(uint64_t key, size_t hint) const;
  // Calls fn(j, offset) for every leaf j whose cell lies within `radius_cells` of leaf i's along
  // each axis (leaf i itself included, offset 0), z outermost, x innermost; cells outside the
  // grid are skipped. The neighbourhood of the normals, the materials and their checks.
  template <typename Fn>
  void ForEachNeighbour(size_t i, int radius_cells, Fn&& fn) const;
  // Nodes of the pointer octree these leaves imply (root to leaves), for storage reports.
  size_t NodeCount() const;

 private:
  OctreeGrid grid_;
  std::vector<uint64_t> keys_;
};

template <typename Fn>
void Octree::ForEachNeighbour(size_t i, int r, Fn&& fn) const {
  const Eigen::Vector3i cell = MortonDecode(keys_[i]);
  const int64_t limit = (int64_t{1} << grid_.levels()) - 1;
  for (int dz = -r; dz <= r; ++dz) {
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const Eigen::Vector3i offset(dx, dy, dz);
        const Eigen::Vector3i c = cell + offset;
        if ((c.array() < 0).any() || (c.cast<int64_t>().array() > limit).any()) continue;
        if (auto j = FindKeyNear(MortonEncode(c.x(), c.y(), c.z()), i)) fn(*j, offset);
      }
    }
  }
}

}  // namespace lumitree
