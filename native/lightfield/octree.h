// The sparse octree of the thesis (§2.2, fig. 2.1) stored as a linear octree: its leaves' Morton
// (Z-order) keys, sorted. A leaf is a cube of edge `voxel_m`; the node `levels` above a leaf is
// the key shifted right by 3 * levels, so parents, siblings and the traversal order of a pointer
// octree are all implicit, at 8 bytes per leaf and no per-node pointers.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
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
  // The cell (integer coordinates along each axis) containing the point, as KeyOf finds it.
  std::optional<Eigen::Vector3i> CellContaining(const Eigen::Vector3d& point_m) const;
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
  // The index of the first key not below `key` (leaf_count() if none), searched for the same way.
  size_t LowerBoundNear(uint64_t key, size_t hint) const;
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
  const int limit = static_cast<int>((int64_t{1} << grid_.levels()) - 1);
  const Eigen::Vector3i lo = (cell.array() - r).max(0).matrix();
  const Eigen::Vector3i hi = (cell.array() + r).min(limit).matrix();
  const int side = 2 * r + 1;
  constexpr int kMaxWindowCells = 125;  // radius 2, the normals'
  if (side * side * side <= kMaxWindowCells) {
    // The window's leaves, found by walking the keys of each aligned 4 x 4 x 4 block it overlaps
    // (64 consecutive Morton codes, at most 8 blocks up to radius 2), then handed on in the
    // window's own order: one search per block rather than one per cell.
    constexpr uint32_t kNone = ~uint32_t{0};
    uint32_t slot[kMaxWindowCells];
    std::fill(slot, slot + side * side * side, kNone);
    for (int bz = lo.z() >> 2; bz <= hi.z() >> 2; ++bz) {
      for (int by = lo.y() >> 2; by <= hi.y() >> 2; ++by) {
        for (int bx = lo.x() >> 2; bx <= hi.x() >> 2; ++bx) {
          const uint64_t base = MortonEncode(bx << 2, by << 2, bz << 2);
          for (size_t j = LowerBoundNear(base, i); j < keys_.size() && keys_[j] < base + 64; ++j) {
            const Eigen::Vector3i c = MortonDecode(keys_[j]);
            if ((c.array() < lo.array()).any() || (c.array() > hi.array()).any()) continue;
            const Eigen::Vector3i o = c - cell + Eigen::Vector3i::Constant(r);
            slot[(o.z() * side + o.y()) * side + o.x()] = static_cast<uint32_t>(j);
          }
        }
      }
    }
    for (int k = 0; k < side * side * side; ++k) {
      if (slot[k] == kNone) continue;
      fn(size_t{slot[k]},
         Eigen::Vector3i(k % side - r, k / side % side - r, k / (side * side) - r));
    }
    return;
  }
  for (int dz = -r; dz <= r; ++dz) {
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const Eigen::Vector3i offset(dx, dy, dz);
        const Eigen::Vector3i c = cell + offset;
        if ((c.array() < lo.array()).any() || (c.array() > hi.array()).any()) continue;
        if (auto j = FindKeyNear(MortonEncode(c.x(), c.y(), c.z()), i)) fn(*j, offset);
      }
    }
  }
}

}  // namespace lumitree
