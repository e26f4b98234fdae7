#include "lightfield/leaf_normals.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

namespace lumitree {
namespace {

// Points binned into leaves as the light-field builder bins them: each leaf's position is the
// mean of its points; its "towards cameras" vector the sum of the given directions.
struct Binned {
  Octree octree{OctreeGrid(Eigen::Vector3d::Zero(), 1.0, 0), {}};
  std::vector<Eigen::Vector3f> position, towards, truth;
};

template <typename Sampler>
Binned Bin(double voxel_m, size_t count, Sampler sample) {
  std::vector<Eigen::Vector3d> p(count), n(count), v(count);
  Eigen::AlignedBox3d box;
  for (size_t i = 0; i < count; ++i) {
    sample(i, &p[i], &n[i], &v[i]);
    box.extend(p[i]);
  }
  auto grid = OctreeGrid::Covering(box, voxel_m);
  EXPECT_TRUE(grid.ok());
  std::vector<uint64_t> keys(count);
  for (size_t i = 0; i < count; ++i) keys[i] = *grid->KeyOf(p[i]);
  std::vector<uint64_t> sorted = keys;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  Binned b;
  b.octree = Octree(grid.value(), sorted);
  const size_t leaves = sorted.size();
  std::vector<Eigen::Vector3d> sum(leaves, Eigen::Vector3d::Zero()), nsum = sum, vsum = sum;
  std::vector<int> cnt(leaves, 0);
  for (size_t i = 0; i < count; ++i) {
    const size_t j = *b.octree.FindKey(keys[i]);
    sum[j] += p[i], nsum[j] += n[i], vsum[j] += v[i], ++cnt[j];
  }
  for (size_t j = 0; j < leaves; ++j) {
    b.position.push_back((sum[j] / cnt[j]).cast<float>());
    b.towards.push_back(vsum[j].cast<float>());
    b.truth.push_back(nsum[j].normalized().cast<float>());
  }
  return b;
}

std::vector<double> AngleErrorsDeg(const Binned& b, const LeafNormals& n) {
  std::vector<double> e;
  for (size_t i = 0; i < b.truth.size(); ++i) {
    const double c = std::clamp<double>(n.normal[i].dot(b.truth[i]), -1.0, 1.0);
    e.push_back(std::acos(c) * 180.0 / M_PI);
  }
  return e;
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

// A unit sphere seen from outside: dense surface points, cameras on the normal's side.
Binned Sphere(double voxel_m, double depth_noise_m, double grazing) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  return Bin(voxel_m, 400000,
             [&](size_t, Eigen::Vector3d* p, Eigen::Vector3d* n, Eigen::Vector3d* v) {
               *n = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
               *p = *n * (1.0 + depth_noise_m * g(rng));
               // The view direction: the normal tilted towards a tangent, down to `grazing` cosine.
               const Eigen::Vector3d t = n->unitOrthogonal();
               *v = (grazing * *n + std::sqrt(1.0 - grazing * grazing) * t).normalized();
             });
}

TEST(LeafNormals, SmoothSphereWithinTwoDegreesMedian) {
  const Binned b = Sphere(0.05, 0.0, 0.9);
  const LeafNormals n = EstimateLeafNormals(b.octree, b.position, b.towards, {});
  const auto e = AngleErrorsDeg(b, n);
  // Measured: median 0.45 deg, 99th percentile 2.0 deg (7219 leaves of about 55 random surface
  // points each: the jitter of the leaf means dominates). The goal is a median of 2 deg.
  EXPECT_LT(Percentile(e, 0.5), 1.0);
  EXPECT_LT(Percentile(e, 0.99), 4.0);
  EXPECT_EQ(n.fallbacks, 0u);
  for (const auto& v : n.normal) ASSERT_TRUE(v.allFinite());
}

TEST(LeafNormals, DepthNoiseOfAFifthOfAVoxelStaysUnderTwoDegrees) {
  const Binned b = Sphere(0.05, 0.01, 0.9);
  const auto e = AngleErrorsDeg(b, EstimateLeafNormals(b.octree, b.position, b.towards, {}));
  // Measured: median 1.36 deg with sigma = 0.01 m of radial noise on 0.05 m leaves; the goal
  // (2 deg) is the bound.
  EXPECT_LT(Percentile(e, 0.5), 2.0);
}

TEST(LeafNormals, GrazingViewsStillOrientTheNormalOutwards) {
  // Every camera sees the surface at 87 deg from its normal (cosine 0.05).
  const Binned b = Sphere(0.05, 0.0, 0.05);
  const auto e = AngleErrorsDeg(b, EstimateLeafNormals(b.octree, b.position, b.towards, {}));
  // Measured: median 0.45 deg, worst 2.4 deg: not one leaf flipped to the inside.
  EXPECT_LT(Percentile(e, 0.5), 1.0);
  EXPECT_LT(Percentile(e, 1.0), 90.0);
}

TEST(LeafNormals, EdgesOfACubeAreWorseButFinite) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> face(0, 5);
  const Binned b =
      Bin(0.05, 300000, [&](size_t, Eigen::Vector3d* p, Eigen::Vector3d* n, Eigen::Vector3d* v) {
        const int f = face(rng), axis = f / 2;
        const double sign = f % 2 ? 1.0 : -1.0;
        *p = Eigen::Vector3d(u(rng), u(rng), u(rng));
        (*p)(axis) = sign;
        *n = Eigen::Vector3d::Zero();
        (*n)(axis) = sign;
        *v = *n;
      });
  const LeafNormals n = EstimateLeafNormals(b.octree, b.position, b.towards, {});
  std::vector<double> flat, edge;
  const auto e = AngleErrorsDeg(b, n);
  for (size_t i = 0; i < e.size(); ++i) {
    const Eigen::Vector3f a = b.position[i].cwiseAbs();
    const int near_faces = (a.array() > 0.9f).count();  // within 2 leaves of a face
    (near_faces >= 2 ? edge : flat).push_back(e[i]);
  }
  // Measured: flat median 0.0 deg; within two leaves of an edge the plane straddles two faces,
  // median 25 deg. Faces are exact; edges are where the 2 deg goal does not hold.
  EXPECT_LT(Percentile(flat, 0.5), 0.5);
  EXPECT_GT(Percentile(edge, 0.5), 2.0);
  EXPECT_LT(Percentile(edge, 0.5), 45.0);
}

TEST(LeafNormals, CollinearAndLonelyLeavesFallBackToTheViewDirection) {
  // A line of leaves (rank-deficient scatter) and one isolated leaf.
  const Binned b =
      Bin(0.05, 2000, [&](size_t i, Eigen::Vector3d* p, Eigen::Vector3d* n, Eigen::Vector3d* v) {
        *p = i < 1999 ? Eigen::Vector3d(0.001 * i, 0.01, 0.01) : Eigen::Vector3d(5.0, 5.0, 5.0);
        *n = Eigen::Vector3d::UnitZ();
        *v = Eigen::Vector3d(0.0, 0.6, 0.8);
      });
  const LeafNormals n = EstimateLeafNormals(b.octree, b.position, b.towards, {});
  EXPECT_EQ(n.fallbacks, b.position.size());
  for (size_t i = 0; i < n.normal.size(); ++i) {
    EXPECT_EQ(n.source[i], NormalSource::kViewFallback);
    EXPECT_NEAR(n.normal[i].dot(Eigen::Vector3f(0.0f, 0.6f, 0.8f)), 1.0f, 1e-5f);
  }
}

TEST(LeafNormals, FarFromTheOriginIsAsAccurate) {
  // A plane 1e4 m from the origin: float positions, double scatter centred on the leaf.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  const Binned b =
      Bin(0.02, 100000, [&](size_t, Eigen::Vector3d* p, Eigen::Vector3d* n, Eigen::Vector3d* v) {
        *p = Eigen::Vector3d(1e4 + u(rng), 1e4 + u(rng), 1e4);
        *n = *v = Eigen::Vector3d::UnitZ();
      });
  const auto e = AngleErrorsDeg(b, EstimateLeafNormals(b.octree, b.position, b.towards, {}));
  // float32 at 1e4 m resolves 1 mm; leaves are 20 mm. Measured median 0.0 deg.
  EXPECT_LT(Percentile(e, 0.5), 0.5);
}

}  // namespace
}  // namespace lumitree
