// A pinhole camera as the dataset describes it (README.md, "Dataset"): Blender/OpenGL camera axes
// (looking down -Z, +Y up), camera-to-world pose, pixel (i, j) centred at (i + 0.5, j + 0.5) with j
// growing downwards, and planar depth (distance along the view axis, not along the ray).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>

namespace lumitree {

struct PinholeCamera {
  int width_px = 0;
  int height_px = 0;
  double fl_x_px = 0.0;  // focal length, pixels
  double fl_y_px = 0.0;
  double cx_px = 0.0;  // principal point, pixels from the top-left image corner
  double cy_px = 0.0;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();

  Eigen::Vector3d CentreInWorld() const { return world_from_cam.translation(); }

  // The world point seen at the centre of pixel (i, j) at planar depth `depth_m`.
  Eigen::Vector3d UnprojectPixel(int i, int j, double depth_m) const;

  struct Projection {
    Eigen::Vector2d pixel;  // continuous pixel coordinates (centre of pixel i is i + 0.5)
    double depth_m;         // planar depth, > 0 in front of the camera
  };
  // Where a world point lands, or nothing when it is not in front of the camera.
  std::optional<Projection> Project(const Eigen::Vector3d& point_in_world) const;
};

// Builds world_from_cam from a row-major 4x4 camera-to-world matrix. Returns false when the
// upper-left 3x3 is not a rotation (to 1e-4): scale or shear in a camera pose is not supported.
bool PoseFromMatrix(const Eigen::Matrix4d& cam_to_world, Eigen::Isometry3d* world_from_cam);

}  // namespace lumitree
