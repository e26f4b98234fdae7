#include "lightfield/sample.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

namespace lumitree {
namespace {

double AngleRad(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const Eigen::Vector3d x = a.cast<double>(), y = b.cast<double>();
  return std::atan2(x.cross(y).norm(), x.dot(y));
}

// Directions that stress the octahedral map: the poles, the equator (where the lower hemisphere
// folds over), the axes and the octant edges, each nudged by a few ulps, and random ones.
std::vector<Eigen::Vector3f> HardDirections() {
  std::vector<Eigen::Vector3f> d;
  for (float z : {1.0f, -1.0f, 0.0f, 1e-7f, -1e-7f, 0.5f, -0.5f}) {
    for (float a = 0.0f; a < 6.3f; a += 0.0625f) {
      const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
      d.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    for (float sign : {1.0f, -1.0f}) {
      Eigen::Vector3f e = Eigen::Vector3f::Zero();
      e[axis] = sign;
      d.push_back(e);
      d.push_back((e + Eigen::Vector3f::Constant(1e-6f)).normalized());
    }
  }
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  for (int i = 0; i < 200000; ++i)
    d.push_back(Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized());
  return d;
}

TEST(LightFieldSample, DirectionsComeBackUnitAndWithinTheirQuantisation) {
  double worst = 0.0;
  for (const Eigen::Vector3f& d : HardDirections()) {
    const Eigen::Vector3f back = LightFieldSample(Eigen::Vector3f::Ones(), d, 0).dir_to_camera();
    ASSERT_TRUE(back.allFinite()) << d.transpose();
    EXPECT_NEAR(back.norm(), 1.0f, 1e-6f);
    worst = std::max(worst, AngleRad(d, back));
  }
  // Measured: 4.8e-8 rad over these directions, the rounding of the float vector itself (a
  // 16-bit grid gave 4.3e-5).
  EXPECT_LT(worst, 1e-7);
}

TEST(LightFieldSample, ColourIsKeptExactly) {
  const Eigen::Vector3f rgb(1.0f, 1e-30f, 12345.678f);
  EXPECT_EQ(LightFieldSample(rgb, Eigen::Vector3f::UnitZ(), 0).rgb(), rgb);
}

TEST(LightFieldSample, ViewAndSurfelOffsetRoundTrip) {
  LightFieldSample s(Eigen::Vector3f::Ones(), Eigen::Vector3f::UnitX(), 70000);
  EXPECT_EQ(s.view(), 70000u);
  EXPECT_EQ(s.uv_m(), Eigen::Vector2f::Zero());
  s.set_uv_m(Eigen::Vector2f(0.0123f, -0.0045f));
  EXPECT_NEAR(s.uv_m().x(), 0.0123f, 0.0123f * 0x1p-11f);
  EXPECT_NEAR(s.uv_m().y(), -0.0045f, 0.0045f * 0x1p-11f);
  EXPECT_EQ(sizeof(LightFieldSample), 28u);
}

TEST(LightFieldSample, DistanceIsKeptExactlyUntilTheSurfelOffsetReplacesIt) {
  for (float d : {0x1p-20f, 0.5f, 3.0f, 1234.5678f}) {
    LightFieldSample s(Eigen::Vector3f::Ones(), Eigen::Vector3f::UnitY(), 7, d);
    EXPECT_EQ(s.distance_m(), d);
    EXPECT_EQ(s.view(), 7u);
    EXPECT_EQ(s.dir_to_camera(), Eigen::Vector3f::UnitY());
    s.set_uv_m(Eigen::Vector2f(0.25f, -0.5f));
    EXPECT_EQ(s.uv_m(), Eigen::Vector2f(0.25f, -0.5f));
  }
}

}  // namespace
}  // namespace lumitree
