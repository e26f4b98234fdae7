#include "appearance/normal_gradients.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>

#include "geometry/tangent_basis.h"

namespace lumitree {
namespace {

// Neighbours whose normal is more than 45 degrees from the leaf's lie across a crease, not on
// the same smooth surface.
constexpr float kMinNormalCos = 0.7071f;
// The fit's normal matrix must have its smaller eigenvalue at least this share of a squared
// voxel per neighbour: offsets spread along both tangent axes (an rms of a quarter voxel or
// more), not a line of neighbours along an edge, which leaves the turn across it undetermined.
constexpr float kMinSpreadVoxels2 = 0.0625f;

using CellKey = uint64_t;

// Cells of kReachVoxels voxels, packed 21 bits an axis (a million cells either side of the
// origin, far beyond any capture).
CellKey KeyOf(const Eigen::Vector3i& c) {
  constexpr int64_t kOffset = 1 << 20;
  const auto axis = [](int v) { return static_cast<uint64_t>((v + kOffset) & 0x1fffff); };
  return axis(c.x()) | (axis(c.y()) << 21) | (axis(c.z()) << 42);
}

// Clamped to the packed range first: a model file may hold any finite position, and a float
// beyond int's range does not convert.
Eigen::Vector3i CellOf(const Eigen::Vector3f& p_m, float cell_m) {
  constexpr float kLimit = static_cast<float>((1 << 20) - 2);
  return (p_m / cell_m).array().floor().max(-kLimit).min(kLimit).cast<int>();
}

}  // namespace

NormalGradients::NormalGradients(std::span<const Eigen::Vector3f> position_m,
                                 std::span<const Eigen::Vector3f> normal,
                                 std::span<const uint16_t> group, double voxel_m)
    : voxel_m_(static_cast<float>(voxel_m)), index_(position_m.size(), kNone) {
  const float cell_m = kReachVoxels * voxel_m_, reach_m = kReachVoxels * voxel_m_;
  if (!(cell_m > 0.0f)) return;
  // The grouped leaves by cell, sorted by (cell, leaf) so lookups are order-free.
  std::vector<std::pair<CellKey, uint32_t>> cells;
  for (size_t l = 0; l < position_m.size(); ++l) {
    if (group[l] != kNoGroup) cells.emplace_back(KeyOf(CellOf(position_m[l], cell_m)), l);
  }
  std::sort(cells.begin(), cells.end());
  for (const auto& entry : cells) {
    const uint32_t l = entry.second;
    const Eigen::Vector3f& p = position_m[l];
    const Eigen::Vector3f& n = normal[l];
    const TangentBasis t = TangentBasisOf(n);
    // Normal equations of b = M a: a the neighbour's offset, b its normal's change, both in
    // the leaf's tangent axes.
    Eigen::Matrix2f ata = Eigen::Matrix2f::Zero(), atb = Eigen::Matrix2f::Zero();
    int count = 0;
    const Eigen::Vector3i c = CellOf(p, cell_m);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const CellKey k = KeyOf(c + Eigen::Vector3i(dx, dy, dz));
          auto it = std::lower_bound(cells.begin(), cells.end(), std::make_pair(k, uint32_t{0}));
          for (; it != cells.end() && it->first == k; ++it) {
            const uint32_t j = it->second;
            if (j == l || group[j] != group[l] || normal[j].dot(n) < kMinNormalCos) continue;
            const Eigen::Vector3f d = position_m[j] - p;
            if (d.norm() > reach_m) continue;
            const Eigen::Vector3f dn = normal[j] - n;
            const Eigen::Vector2f a(d.dot(t.u), d.dot(t.v)), b(dn.dot(t.u), dn.dot(t.v));
            ata += a * a.transpose();
            atb += a * b.transpose();
            ++count;
          }
        }
      }
    }
    if (count < kMinNeighbours) continue;
    const float min_eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2f>(ata).eigenvalues()(0);
    if (!(min_eig >= kMinSpreadVoxels2 * voxel_m_ * voxel_m_ * count)) continue;
    // ata M = atb gives M transposed in the row convention b^T = a^T M; the shape operator is
    // self-adjoint, so its symmetric part is kept, which also halves the noise of the fit.
    const Eigen::Matrix2f m = ata.ldlt().solve(atb);
    const Eigen::Matrix2f shape = 0.5f * (m + m.transpose());
    Eigen::Matrix<float, 3, 2> axes;
    axes << t.u, t.v;
    const Eigen::Matrix3f g = axes * shape * axes.transpose();
    if (!g.allFinite()) continue;
    index_[l] = static_cast<uint32_t>(gradient_.size());
    gradient_.push_back(g);
  }
}

Eigen::Vector3f NormalGradients::NormalAt(size_t leaf, const Eigen::Vector3f& normal,
                                          const Eigen::Vector3f& offset_m) const {
  if (leaf >= index_.size() || index_[leaf] == kNone) return normal;
  const float length = offset_m.norm();
  const Eigen::Vector3f offset = length > voxel_m_ ? offset_m * (voxel_m_ / length) : offset_m;
  const Eigen::Vector3f turned = normal + gradient_[index_[leaf]] * offset;
  const float norm = turned.norm();
  return norm > 0.5f ? Eigen::Vector3f(turned / norm) : normal;
}

}  // namespace lumitree
