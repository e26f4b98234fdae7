#include "lightfield/octree.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "util/check.h"

namespace lumitree {
namespace {

// Spreads the low 21 bits of v so that there are two zero bits between each.
uint64_t Spread3(uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

uint32_t Compact3(uint64_t v) {
  v &= 0x1249249249249249ull;
  v = (v ^ (v >> 2)) & 0x10c30c30c30c30c3ull;
  v = (v ^ (v >> 4)) & 0x100f00f00f00f00full;
  v = (v ^ (v >> 8)) & 0x1f0000ff0000ffull;
  v = (v ^ (v >> 16)) & 0x1f00000000ffffull;
  v = (v ^ (v >> 32)) & 0x1fffff;
  return static_cast<uint32_t>(v);
}

}  // namespace

uint64_t MortonEncode(uint32_t x, uint32_t y, uint32_t z) {
  return Spread3(x) | Spread3(y) << 1 | Spread3(z) << 2;
}

Eigen::Vector3i MortonDecode(uint64_t key) {
  return Eigen::Vector3i(Compact3(key), Compact3(key >> 1), Compact3(key >> 2));
}

OctreeGrid::OctreeGrid(const Eigen::Vector3d& origin_m, double voxel_m, int levels)
    : origin_m_(origin_m), voxel_m_(voxel_m), levels_(levels) {}

Result<OctreeGrid> OctreeGrid::Covering(const Eigen::AlignedBox3d& bounds, double voxel_m) {
  if (bounds.isEmpty() || !(voxel_m > 0.0) || !std::isfinite(voxel_m)) {
    return Status::Error("octree: empty bounds or non-positive voxel size");
  }
  const double extent = bounds.sizes().maxCoeff();
  // +1 cell so that a point exactly on the upper bound is still inside.
  const double cells = std::floor(extent / voxel_m) + 1.0;
  int levels = 0;
  while (levels <= kMaxLevels && std::ldexp(1.0, levels) < cells) ++levels;
  if (levels > kMaxLevels) {
    return Status::Error("octree: voxel " + std::to_string(voxel_m) +
                         " m is too small for a scene " + std::to_string(extent) +
                         " m across (more than 2^21 cells per axis)");
  }
  return OctreeGrid(bounds.min(), voxel_m, levels);
}

std::optional<uint64_t> OctreeGrid::KeyOf(const Eigen::Vector3d& point_m) const {
  const std::optional<Eigen::Vector3i> c = CellContaining(point_m);
  if (!c) return std::nullopt;
  return MortonEncode(static_cast<uint32_t>(c->x()), static_cast<uint32_t>(c->y()),
                      static_cast<uint32_t>(c->z()));
}

std::optional<Eigen::Vector3i> OctreeGrid::CellContaining(const Eigen::Vector3d& point_m) const {
  const double n = std::ldexp(1.0, levels_);
  Eigen::Vector3i c;
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((point_m[a] - origin_m_[a]) / voxel_m_);
    if (!(f >= 0.0 && f < n)) return std::nullopt;  // also rejects NaN
    c[a] = static_cast<int>(f);
  }
  return c;
}

Eigen::Vector3i OctreeGrid::CellOf(uint64_t key) const { return MortonDecode(key); }

Eigen::Vector3d OctreeGrid::CellCentre(uint64_t key) const {
  return origin_m_ + (CellOf(key).cast<double>().array() + 0.5).matrix() * voxel_m_;
}

Eigen::AlignedBox3d OctreeGrid::CellBox(uint64_t key) const {
  const Eigen::Vector3d lo = origin_m_ + CellOf(key).cast<double>() * voxel_m_;
  return Eigen::AlignedBox3d(lo, lo + Eigen::Vector3d::Constant(voxel_m_));
}

Octree::Octree(OctreeGrid grid, std::vector<uint64_t> sorted_unique_keys)
    : grid_(grid), keys_(std::move(sorted_unique_keys)) {
  // FindKey's binary search and every neighbour walk rely on it.
  LUMITREE_CHECK(std::adjacent_find(keys_.begin(), keys_.end(), std::greater_equal<>()) ==
                 keys_.end());
}

std::optional<size_t> Octree::FindKey(uint64_t key) const {
  auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
  if (it == keys_.end() || *it != key) return std::nullopt;
  return static_cast<size_t>(it - keys_.begin());
}

size_t Octree::LowerBoundNear(uint64_t key, size_t hint) const {
  const size_t n = keys_.size();
  if (n == 0) return 0;
  hint = std::min(hint, n - 1);
  // The key's place lies in [lo, hi): found by doubling the step from the hint until a key on
  // the other side of `key` is met.
  size_t lo = 0, hi = n;
  if (keys_[hint] < key) {
    size_t below = hint;  // keys_[below] < key
    for (size_t step = 1;; step *= 2) {
      if (step >= n - hint) {
        lo = below + 1;
        break;
      }
      const size_t probe = hint + step;
      if (keys_[probe] >= key) {
        lo = below + 1;
        hi = probe + 1;
        break;
      }
      below = probe;
    }
  } else {
    size_t above = hint;  // keys_[above] >= key
    for (size_t step = 1;; step *= 2) {
      if (step > hint) {
        hi = above + 1;
        break;
      }
      const size_t probe = hint - step;
      if (keys_[probe] < key) {
        lo = probe + 1;
        hi = above + 1;
        break;
      }
      above = probe;
    }
  }
  return static_cast<size_t>(std::lower_bound(keys_.begin() + lo, keys_.begin() + hi, key) -
                             keys_.begin());
}

std::optional<size_t> Octree::FindKeyNear(uint64_t key, size_t hint) const {
  const size_t j = LowerBoundNear(key, hint);
  if (j == keys_.size() || keys_[j] != key) return std::nullopt;
  return j;
}

std::optional<size_t> Octree::FindLeaf(const Eigen::Vector3d& point_m) const {
  auto key = grid_.KeyOf(point_m);
  if (!key) return std::nullopt;
  return FindKey(*key);
}

size_t Octree::NodeCount() const {
  // Distinct prefixes at every level; keys are sorted, so equal prefixes are adjacent.
  size_t nodes = 0;
  for (int level = 0; level <= grid_.levels(); ++level) {
    const int shift = 3 * level;
    for (size_t i = 0; i < keys_.size(); ++i) {
      if (i == 0 || (keys_[i] >> shift) != (keys_[i - 1] >> shift)) ++nodes;
    }
  }
  return nodes;
}

}  // namespace lumitree
