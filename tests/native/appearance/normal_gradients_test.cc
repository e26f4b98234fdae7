#include "appearance/normal_gradients.h"

#include <gtest/gtest.h>

#include <cmath>

namespace lumitree {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Leaves on a regular grid of a sphere's cap about +Z, a voxel apart, with their exact normals.
struct Cap {
  std::vector<Eigen::Vector3f> position_m, normal;
  std::vector<uint16_t> group;
};

Cap SphereCap(float radius_m, float voxel_m, int half_width) {
  Cap c;
  for (int i = -half_width; i <= half_width; ++i) {
    for (int j = -half_width; j <= half_width; ++j) {
      const float x = i * voxel_m, y = j * voxel_m;
      const Eigen::Vector3f n =
          Eigen::Vector3f(x, y, std::sqrt(radius_m * radius_m - x * x - y * y)) / radius_m;
      c.position_m.push_back(radius_m * n);
      c.normal.push_back(n);
      c.group.push_back(0);
    }
  }
  return c;
}

double AngleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp(static_cast<double>(a.normalized().dot(b.normalized())), -1.0, 1.0)) *
         180.0 / kPi;
}

TEST(NormalGradients, FollowTheNormalAcrossASphere) {
  // A sphere 8 voxels in radius: across one voxel the normal turns by 7 degrees.
  const float voxel = 0.02f, radius = 8 * voxel;
  const Cap cap = SphereCap(radius, voxel, 3);
  const NormalGradients g(cap.position_m, cap.normal, cap.group, voxel);
  const size_t centre = cap.position_m.size() / 2;
  ASSERT_EQ(g.fitted(), cap.position_m.size());
  for (const Eigen::Vector3f& offset :
       {Eigen::Vector3f(0.5f * voxel, 0, 0), Eigen::Vector3f(0, -0.4f * voxel, 0),
        Eigen::Vector3f(0.3f * voxel, 0.3f * voxel, 0)}) {
    const Eigen::Vector3f p = cap.position_m[centre] + offset;
    const Eigen::Vector3f truth = p.normalized();  // the sphere's normal below that point
    const double without = AngleDeg(cap.normal[centre], truth);
    const double with = AngleDeg(g.NormalAt(centre, cap.normal[centre], offset), truth);
    // Measured: under 0.0001 degrees with the gradient (on a sphere, n + offset / radius
    // normalised is the exact normal below the offset), against 2.9-3.6 degrees without it.
    EXPECT_LT(with, 0.01) << offset.transpose();
    EXPECT_GT(without, 2.5) << offset.transpose();
  }
  // Nothing turns without an offset, and an offset past one voxel is clamped to it.
  EXPECT_LT(
      AngleDeg(g.NormalAt(centre, cap.normal[centre], Eigen::Vector3f::Zero()), cap.normal[centre]),
      1e-6);
  const Eigen::Vector3f far = g.NormalAt(centre, cap.normal[centre], {10 * voxel, 0, 0});
  const Eigen::Vector3f one = g.NormalAt(centre, cap.normal[centre], {voxel, 0, 0});
  EXPECT_LT(AngleDeg(far, one), 1e-4);
}

TEST(NormalGradients, NoTurnOnAPlaneAndNoFitWithoutSpread) {
  const float voxel = 0.02f;
  Cap plane;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      plane.position_m.emplace_back(i * voxel, j * voxel, 1.0f);
      plane.normal.push_back(Eigen::Vector3f::UnitZ());
      plane.group.push_back(3);
    }
  }
  const NormalGradients g(plane.position_m, plane.normal, plane.group, voxel);
  EXPECT_EQ(g.fitted(), plane.position_m.size());
  EXPECT_LT(AngleDeg(g.NormalAt(12, Eigen::Vector3f::UnitZ(), {0.5f * voxel, 0.5f * voxel, 0}),
                     Eigen::Vector3f::UnitZ()),
            1e-4);
  // A line of leaves (along an edge) determines no turn across it: no gradient, the normal
  // stays the leaf's own.
  Cap line;
  for (int i = -3; i <= 3; ++i) {
    line.position_m.emplace_back(i * voxel, 0.0f, 0.0f);
    line.normal.push_back(Eigen::Vector3f(0.1f * i, 0.0f, 1.0f).normalized());
    line.group.push_back(0);
  }
  const NormalGradients gl(line.position_m, line.normal, line.group, voxel);
  EXPECT_EQ(gl.fitted(), 0u);
  EXPECT_EQ(gl.NormalAt(3, line.normal[3], {0, 0.5f * voxel, 0}), line.normal[3]);
}

TEST(NormalGradients, OtherGroupsAndCreasesAreNotNeighbours) {
  const float voxel = 0.02f, radius = 8 * voxel;
  Cap cap = SphereCap(radius, voxel, 2);
  const size_t centre = cap.position_m.size() / 2;
  const NormalGradients alone(cap.position_m, cap.normal, cap.group, voxel);
  const Eigen::Vector3f offset(0.5f * voxel, 0, 0);
  const Eigen::Vector3f reference = alone.NormalAt(centre, cap.normal[centre], offset);
  // Leaves of another material, and leaves of the same one whose normals stand at 60 degrees
  // (across a crease), both at the same places, change nothing.
  const size_t n = cap.position_m.size();
  for (size_t i = 0; i < n; ++i) {
    cap.position_m.push_back(cap.position_m[i]);
    cap.normal.push_back(Eigen::Vector3f(0.8660f, 0.0f, 0.5f));
    cap.group.push_back(i % 2 ? 0 : 1);
  }
  const NormalGradients mixed(cap.position_m, cap.normal, cap.group, voxel);
  EXPECT_LT(AngleDeg(mixed.NormalAt(centre, cap.normal[centre], offset), reference), 1e-5);
  // A leaf in no group is not fitted.
  cap.group[centre] = NormalGradients::kNoGroup;
  const NormalGradients skipped(cap.position_m, cap.normal, cap.group, voxel);
  EXPECT_EQ(skipped.NormalAt(centre, cap.normal[centre], offset), cap.normal[centre]);
}

// Positions far beyond any capture (a model file may hold any finite value) share clamped cells
// and fit nothing wrong: no overflow, and no gradient where the neighbours are not within reach.
TEST(NormalGradients, FarPositionsAreClampedNotOverflowed) {
  const std::vector<Eigen::Vector3f> position = {
      {1e30f, -1e30f, 0.0f}, {1e30f, -1e30f, 1e25f}, {-3e38f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}};
  const std::vector<Eigen::Vector3f> normal(4, Eigen::Vector3f::UnitZ());
  const std::vector<uint16_t> group(4, 0);
  const NormalGradients g(position, normal, group, 1e-6);
  EXPECT_EQ(g.fitted(), 0u);
  EXPECT_EQ(g.NormalAt(0, normal[0], {1.0f, 0.0f, 0.0f}), normal[0]);
}

}  // namespace
}  // namespace lumitree
