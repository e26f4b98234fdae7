#include "geometry/camera.h"

namespace lumitree {

Eigen::Vector3d PinholeCamera::UnprojectPixel(int i, int j, double depth_m) const {
  const double x = (i + 0.5 - cx_px) / fl_x_px * depth_m;
  const double y = -(j + 0.5 - cy_px) / fl_y_px * depth_m;  // image j down, camera +Y up
  return world_from_cam * Eigen::Vector3d(x, y, -depth_m);
}

std::optional<PinholeCamera::Projection> PinholeCamera::Project(
    const Eigen::Vector3d& point_in_world) const {
  const Eigen::Vector3d p = world_from_cam.inverse() * point_in_world;
  const double depth_m = -p.z();
  if (!(depth_m > 0.0)) return std::nullopt;
  return Projection{
      Eigen::Vector2d(cx_px + fl_x_px * p.x() / depth_m, cy_px - fl_y_px * p.y() / depth_m),
      depth_m};
}

bool PoseFromMatrix(const Eigen::Matrix4d& cam_to_world, Eigen::Isometry3d* world_from_cam) {
  const Eigen::Matrix3d r = cam_to_world.topLeftCorner<3, 3>();
  // 1e-4: poses arrive as JSON decimals of float32 matrices; a true scale or shear is far larger.
  if (!(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-4) || r.determinant() < 0) {
    return false;
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  // Re-orthonormalise so that inverse() is exact.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  pose.linear() = svd.matrixU() * svd.matrixV().transpose();
  pose.translation() = cam_to_world.topRightCorner<3, 1>();
  *world_from_cam = pose;
  return true;
}

}  // namespace lumitree
