// How each leaf's normal turns across its surfel (native/README.md, "Rendering"). A leaf stores
// one normal, but on a curved surface the normal a few millimetres from the leaf's position is
// another: across one voxel of a sphere a few voxels wide it turns by degrees, and a sharp
// highlight evaluated with the leaf's one normal lands on whole leaves, blocky and displaced.
// The gradient is fitted, not stored: the neighbouring leaves of the same group (a material)
// already hold the normals at their positions, and a least-squares fit of their differences
// against their offsets in the leaf's tangent plane gives the 2 x 2 shape operator, kept here
// as the 3 x 3 world-frame map from a tangent offset to the normal's change.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace lumitree {

class NormalGradients {
 public:
  static constexpr uint16_t kNoGroup = 0xffff;
  // Neighbours count within this many voxels of a leaf's position.
  static constexpr float kReachVoxels = 2.0f;
  // A fit needs at least this many neighbours, spread along both tangent axes.
  static constexpr int kMinNeighbours = 3;

  NormalGradients() = default;
  // Fits every leaf whose group is not kNoGroup, from the leaves of its group within reach.
  // `normal` is unit, world frame. Deterministic: the result does not depend on the order in
  // which cells or neighbours are visited beyond the leaf order.
  NormalGradients(std::span<const Eigen::Vector3f> position_m,
                  std::span<const Eigen::Vector3f> normal, std::span<const uint16_t> group,
                  double voxel_m);

  // The unit normal at world-frame offset `offset_m` from the leaf's position along its surface:
  // `normal` itself where the leaf has no gradient. The offset is clamped to one voxel, as far
  // as a surfel reaches past its leaf.
  Eigen::Vector3f NormalAt(size_t leaf, const Eigen::Vector3f& normal,
                           const Eigen::Vector3f& offset_m) const;
  size_t fitted() const { return gradient_.size(); }

 private:
  static constexpr uint32_t kNone = 0xffffffffu;
  float voxel_m_ = 0.0f;
  std::vector<uint32_t> index_;            // per leaf, into gradient_, or kNone
  std::vector<Eigen::Matrix3f> gradient_;  // d(normal) / d(offset), per metre
};

}  // namespace lumitree
