#include "geometry/direction_map.h"

#include <cmath>
#include <numbers>

namespace lumitree {

DirectionFrame DirectionFrame::AboutAxis(const Eigen::Vector3d& axis_in_world) {
  const Eigen::Vector3d z = axis_in_world.normalized();
  // Any tangent works; pick the world axis least aligned with z so the cross product is large.
  Eigen::Vector3d helper =
      std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x = helper.cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d local_from_world;
  local_from_world.row(0) = x;
  local_from_world.row(1) = y;
  local_from_world.row(2) = z;
  return DirectionFrame(local_from_world);
}

Eigen::Vector2d DirectionFrame::ToDisk(const Eigen::Vector3d& dir_in_world) const {
  const Eigen::Vector3d d = local_from_world_ * dir_in_world;
  const double s = std::hypot(d.x(), d.y());  // sin(polar angle) * |d|
  const double polar_rad = std::atan2(s, d.z());
  if (s == 0.0) {
    // On the axis (centre) or its antipode (every rim point is the antipode; pick azimuth 0).
    return d.z() >= 0.0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d(1.0, 0.0);
  }
  const double r = polar_rad / std::numbers::pi;
  return Eigen::Vector2d(r * d.x() / s, r * d.y() / s);
}

Eigen::Vector3d DirectionFrame::FromDisk(const Eigen::Vector2d& disk) const {
  const double r = std::min(disk.norm(), 1.0);
  const double polar_rad = r * std::numbers::pi;
  const double azimuth_rad = r > 0.0 ? std::atan2(disk.y(), disk.x()) : 0.0;
  const Eigen::Vector3d local(std::sin(polar_rad) * std::cos(azimuth_rad),
                              std::sin(polar_rad) * std::sin(azimuth_rad), std::cos(polar_rad));
  return local_from_world_.transpose() * local;
}

}  // namespace lumitree
