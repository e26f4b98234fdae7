#include "geometry/camera.h"

#include <gtest/gtest.h>

namespace lumitree {
namespace {

// A camera 5 m above the origin looking straight down (-Z world), image 4 x 2 px, f = 2 px.
PinholeCamera DownCamera() {
  PinholeCamera cam;
  cam.width_px = 4;
  cam.height_px = 2;
  cam.fl_x_px = cam.fl_y_px = 2.0;
  cam.cx_px = 2.0;
  cam.cy_px = 1.0;
  cam.world_from_cam = Eigen::Isometry3d::Identity();
  cam.world_from_cam.translation() = Eigen::Vector3d(0, 0, 5);
  return cam;
}

TEST(PinholeCamera, UnprojectsPixelCentresByPlanarDepth) {
  const PinholeCamera cam = DownCamera();
  // Pixel (0, 0) centre is (0.5, 0.5): 1.5 px left of cx, 0.5 px above cy. At planar depth 2 m:
  // x = (0.5 - 2) / 2 * 2 = -1.5, y = +(1 - 0.5) / 2 * 2 = +0.5 (image up is camera +Y), z = -2.
  const Eigen::Vector3d p = cam.UnprojectPixel(0, 0, 2.0);
  EXPECT_NEAR(p.x(), -1.5, 1e-12);
  EXPECT_NEAR(p.y(), 0.5, 1e-12);
  EXPECT_NEAR(p.z(), 3.0, 1e-12);
  // Planar depth: every pixel at depth 2 lands on the plane z = 3, not on a sphere.
  EXPECT_NEAR(cam.UnprojectPixel(3, 1, 2.0).z(), 3.0, 1e-12);
}

TEST(PinholeCamera, ProjectInvertsUnproject) {
  PinholeCamera cam = DownCamera();
  cam.world_from_cam.linear() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 4; ++i) {
      auto pr = cam.Project(cam.UnprojectPixel(i, j, 1.7));
      ASSERT_TRUE(pr.has_value());
      EXPECT_NEAR(pr->pixel.x(), i + 0.5, 1e-9);
      EXPECT_NEAR(pr->pixel.y(), j + 0.5, 1e-9);
      EXPECT_NEAR(pr->depth_m, 1.7, 1e-9);
    }
  }
  EXPECT_FALSE(cam.Project(cam.CentreInWorld() + cam.world_from_cam.linear().col(2)).has_value());
}

TEST(PoseFromMatrix, RejectsScaleAndReflection) {
  Eigen::Isometry3d pose;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  EXPECT_TRUE(PoseFromMatrix(m, &pose));
  m(0, 0) = 2.0;
  EXPECT_FALSE(PoseFromMatrix(m, &pose));
  m(0, 0) = -1.0;
  EXPECT_FALSE(PoseFromMatrix(m, &pose));
}

}  // namespace
}  // namespace lumitree
