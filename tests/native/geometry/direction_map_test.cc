#include "geometry/direction_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace lumitree {
namespace {

Eigen::Vector3d Spherical(double polar_rad, double azimuth_rad) {
  return {std::sin(polar_rad) * std::cos(azimuth_rad), std::sin(polar_rad) * std::sin(azimuth_rad),
          std::cos(polar_rad)};
}

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));  // accurate at 0 and pi, unlike acos
}

TEST(DirectionFrame, PoleMapsToCentreAndBack) {
  const DirectionFrame f;
  EXPECT_EQ(f.ToDisk(Eigen::Vector3d::UnitZ()), Eigen::Vector2d::Zero());
  EXPECT_NEAR(AngleBetween(f.FromDisk(Eigen::Vector2d::Zero()), Eigen::Vector3d::UnitZ()), 0.0,
              1e-15);
  // Just off the pole: no NaN, distance equals polar angle / pi.
  const Eigen::Vector3d tiny = Spherical(1e-12, 2.0);
  const Eigen::Vector2d d = f.ToDisk(tiny);
  ASSERT_TRUE(d.allFinite());
  EXPECT_NEAR(d.norm(), 1e-12 / std::numbers::pi, 1e-20);
}

TEST(DirectionFrame, NinetyDegreesMapsToHalfRadius) {
  const DirectionFrame f;
  for (double az : {0.0, 1.0, 2.5, -3.0}) {
    const Eigen::Vector2d d = f.ToDisk(Spherical(std::numbers::pi / 2, az));
    EXPECT_NEAR(d.norm(), 0.5, 1e-15);
    EXPECT_NEAR(std::atan2(d.y(), d.x()), az, 1e-12);  // rotation = azimuth
    EXPECT_NEAR(AngleBetween(f.FromDisk(d), Spherical(std::numbers::pi / 2, az)), 0.0, 1e-12);
  }
}

TEST(DirectionFrame, AzimuthSeamIsContinuous) {
  // Directions just either side of azimuth +-pi land next to each other in the disk.
  const DirectionFrame f;
  const Eigen::Vector2d a = f.ToDisk(Spherical(0.8, std::numbers::pi - 1e-9));
  const Eigen::Vector2d b = f.ToDisk(Spherical(0.8, -std::numbers::pi + 1e-9));
  EXPECT_LT((a - b).norm(), 1e-8);
  EXPECT_NEAR(AngleBetween(f.FromDisk(a), f.FromDisk(b)), 2e-9 * std::sin(0.8), 1e-12);
}

TEST(DirectionFrame, AntipodeIsFiniteOnTheRim) {
  const DirectionFrame f;
  const Eigen::Vector2d d = f.ToDisk(-Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(d.norm(), 1.0, 1e-15);
  EXPECT_NEAR(AngleBetween(f.FromDisk(d), -Eigen::Vector3d::UnitZ()), 0.0, 1e-12);
  EXPECT_TRUE(f.FromDisk(Eigen::Vector2d(3.0, 4.0)).allFinite());  // outside: clamped to the rim
}

TEST(DirectionFrame, RandomRoundTripAboutAnyAxis) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const DirectionFrame f = trial % 2 ? DirectionFrame::AboutAxis(axis) : DirectionFrame();
    const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector2d d = f.ToDisk(dir);
    ASSERT_LE(d.norm(), 1.0 + 1e-15);
    // Round trip to 1e-9 rad except within 1e-6 rad of the antipode (the rim is one point).
    EXPECT_LT(AngleBetween(f.FromDisk(d), dir), 1e-9) << trial;
    // Distance from the centre is the polar angle about the frame's axis, over pi.
    const Eigen::Vector3d z = trial % 2 ? axis : Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(d.norm() * std::numbers::pi, AngleBetween(dir, z), 1e-12);
  }
}

}  // namespace
}  // namespace lumitree
