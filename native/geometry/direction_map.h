// Directions on the sphere <-> points in the unit disk, by the azimuthal-equidistant projection
// about an axis (the thesis, §2.3 and fig. 2.5; README.md, "Reconstruction"): the distance from the
// disk centre is the polar angle from the axis divided by pi, the rotation about the centre is the
// azimuth. The whole sphere maps into the disk; the axis itself maps to the centre and its antipode
// to the rim.
//
// The thesis's text says "the azimuth angle determines the distance to the quadtree border from the
// midpoint and the polar angle the rotation"; that swaps the two names. We implement the intent,
// which its figure shows: distance ~ polar angle, rotation = azimuth.
//
// Euclidean distance in the disk approximates the angle between directions (times 1/pi) near the
// centre; the thesis (§3.3) relies on this. It is exact along radii and stretched along the rim.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace lumitree {

class DirectionFrame {
 public:
  // The thesis's frame: axis = world +Z.
  DirectionFrame() : local_from_world_(Eigen::Matrix3d::Identity()) {}
  // A frame about any unit axis (for example an estimated surface normal).
  static DirectionFrame AboutAxis(const Eigen::Vector3d& axis_in_world);

  // Unit direction (world) -> disk point with |p| <= 1. Safe at the axis (no acos, no division by
  // zero) and at the antipode (mapped to (1, 0)).
  Eigen::Vector2d ToDisk(const Eigen::Vector3d& dir_in_world) const;
  // Disk point -> unit direction (world). Points outside the disk are first clamped to the rim.
  Eigen::Vector3d FromDisk(const Eigen::Vector2d& disk) const;

  const Eigen::Matrix3d& local_from_world() const { return local_from_world_; }

 private:
  explicit DirectionFrame(const Eigen::Matrix3d& local_from_world)
      : local_from_world_(local_from_world) {}
  Eigen::Matrix3d local_from_world_;
};

}  // namespace lumitree
