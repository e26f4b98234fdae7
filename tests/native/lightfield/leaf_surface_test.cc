// The surfel of one leaf (lightfield/leaf_surface.h): its plane from the points, the fallback
// where the points fix no plane, the turn of its rectangle, and how far it grows towards its
// neighbours.
#include "lightfield/leaf_surface.h"

#include <gtest/gtest.h>

#include <random>

namespace lumitree {
namespace {

constexpr double kVoxel = 0.1;

std::vector<Eigen::Vector3f> PointsOnPlane(const Eigen::Vector3f& n, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.05f, 0.05f);
  const TangentBasis b = TangentBasisOf(n.normalized());
  std::vector<Eigen::Vector3f> p;
  for (int k = 0; k < count; ++k) p.push_back(u(rng) * b.u + u(rng) * b.v);
  return p;
}

Eigen::Vector3f Mean(const std::vector<Eigen::Vector3f>& p) {
  Eigen::Vector3f m = Eigen::Vector3f::Zero();
  for (const auto& x : p) m += x;
  return m / static_cast<float>(p.size());
}

TEST(LeafSurface, PlaneOfTiltedPointsFacesTheCameras) {
  const Eigen::Vector3f n = Eigen::Vector3f(0.3f, -0.2f, 0.9f).normalized();
  const auto p = PointsOnPlane(n, 30, 1);
  const LeafSurface s = FitLeafSurface(p, Mean(p), -n, Eigen::Vector3f::UnitX(), kVoxel, {});
  EXPECT_NEAR(std::abs(s.normal.dot(n)), 1.0f, 1e-4f);
  EXPECT_LT(s.normal.dot(n), 0.0f);  // towards the cameras, which sit on the -n side here
  // The rectangle covers every point.
  const TangentBasis b = s.Basis();
  for (const auto& x : p) {
    const Eigen::Vector2f uv = TangentOffset(b, Mean(p), x);
    EXPECT_GE(uv.x(), s.extent_m(0) - 1e-6f);
    EXPECT_LE(uv.x(), s.extent_m(1) + 1e-6f);
    EXPECT_GE(uv.y(), s.extent_m(2) - 1e-6f);
    EXPECT_LE(uv.y(), s.extent_m(3) + 1e-6f);
  }
}

TEST(LeafSurfaceDegenerate, ALineOneOrNoPointsTakeTheNeighbourhoodNormal) {
  const Eigen::Vector3f neighbourhood = Eigen::Vector3f(0.0f, 0.6f, 0.8f);
  std::vector<Eigen::Vector3f> line;
  for (int k = 0; k < 10; ++k) line.emplace_back(0.01f * k, 0.0f, 0.0f);
  for (const auto& pts :
       {line, std::vector<Eigen::Vector3f>{{0.0f, 0.0f, 0.0f}}, std::vector<Eigen::Vector3f>{}}) {
    const Eigen::Vector3f mean = pts.empty() ? Eigen::Vector3f::Zero() : Mean(pts);
    const LeafSurface s =
        FitLeafSurface(pts, mean, Eigen::Vector3f::UnitZ(), neighbourhood, kVoxel, {});
    EXPECT_TRUE(s.normal.allFinite() && s.extent_m.allFinite());
    EXPECT_NEAR(s.normal.dot(neighbourhood), 1.0f, 1e-4f) << pts.size();
    // Widened to at least half a voxel along each axis.
    EXPECT_GE(s.extent_m(1) - s.extent_m(0), 0.5f * kVoxel - 1e-6f);
    EXPECT_GE(s.extent_m(3) - s.extent_m(2), 0.5f * kVoxel - 1e-6f);
  }
}

TEST(LeafSurface, RectangleTurnsToHugAStripAtAnAngle) {
  // Points on z = 0 in a strip 0.02 wide along the direction 30 degrees from x.
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> along(-0.05f, 0.05f), across(-0.01f, 0.01f);
  const Eigen::Vector3f d(std::cos(0.5236f), std::sin(0.5236f), 0.0f), e(-d.y(), d.x(), 0.0f);
  std::vector<Eigen::Vector3f> p;
  for (int k = 0; k < 200; ++k) p.push_back(along(rng) * d + across(rng) * e);
  const LeafSurface s =
      FitLeafSurface(p, Mean(p), Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitZ(), kVoxel, {});
  // One of the rectangle's axes runs along the strip, to within the search's 2.8-degree step.
  const TangentBasis b = s.Basis();
  EXPECT_GT(std::max(std::abs(b.u.dot(d)), std::abs(b.v.dot(d))), std::cos(0.025f));
}

// A row of leaves along x on the plane z = 0.05: inner sides grow to meet their neighbours, the
// row's two ends stay where the points end.
TEST(LeafSurface, GrowsTowardsNeighboursButNotPastTheSurfacesEdge) {
  const OctreeGrid grid(Eigen::Vector3d::Zero(), kVoxel, 4);
  std::vector<uint64_t> keys;
  std::vector<Eigen::Vector3f> mean;
  std::vector<LeafSurface> surfaces;
  for (uint32_t x = 2; x <= 6; ++x) {
    keys.push_back(MortonEncode(x, 2, 0));
    mean.emplace_back((x + 0.5f) * kVoxel, 2.5f * kVoxel, 0.05f);
    LeafSurface s;
    s.normal = Eigen::Vector3f::UnitZ();
    s.extent_m = Eigen::Vector4f(-0.02f, 0.02f, -0.02f, 0.02f);  // points cover the middle only
    surfaces.push_back(s);
  }
  std::vector<size_t> order(keys.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return keys[a] < keys[b]; });
  std::vector<uint64_t> sorted_keys;
  std::vector<Eigen::Vector3f> sorted_mean;
  std::vector<LeafSurface> sorted_surfaces;
  for (size_t i : order) {
    sorted_keys.push_back(keys[i]);
    sorted_mean.push_back(mean[i]);
    sorted_surfaces.push_back(surfaces[i]);
  }
  const Octree octree(grid, sorted_keys);
  LeafSurfaceOptions o;
  for (size_t leaf = 0; leaf < sorted_keys.size(); ++leaf) {
    const Eigen::Vector4f e =
        ExtendTowardsNeighbours(octree, sorted_mean, sorted_surfaces, leaf, o);
    const uint32_t x = static_cast<uint32_t>(MortonDecode(sorted_keys[leaf]).x());
    const TangentBasis b = sorted_surfaces[leaf].Basis();
    // Which rectangle sides face -x and +x (the basis of +Z is x, y up to sign).
    const int minus_x = b.u.x() > 0.5f ? 0 : b.u.x() < -0.5f ? 1 : b.v.x() > 0.5f ? 2 : 3;
    const int plus_x = minus_x ^ 1;
    const float reach_minus = minus_x % 2 == 0 ? -e(minus_x) : e(minus_x);
    const float reach_plus = plus_x % 2 == 0 ? -e(plus_x) : e(plus_x);
    // To the voxel's boundary (0.05) plus the 0.1-voxel margin where a neighbour lies beyond.
    EXPECT_NEAR(reach_minus, x > 2 ? 0.05f + 0.01f : 0.02f, 1e-5f) << x;
    EXPECT_NEAR(reach_plus, x < 6 ? 0.05f + 0.01f : 0.02f, 1e-5f) << x;
  }
}

}  // namespace
}  // namespace lumitree
