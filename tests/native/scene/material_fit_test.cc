#include "scene/material_fit.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numeric>
#include <random>

#include "scene/specular_cost.h"

namespace lumitree {
namespace {

TEST(SpecularCost, HandComputedResidual) {
  // Normal +Z, light and viewer mirrored about it: the Phong lobe is at its peak, 1.
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ(), l(0.6, 0.0, 0.8), v(-0.6, 0.0, 0.8);
  const SpecularSampleCost c(LobeShape::kPhong, n, {{l, 0.0}}, v, Eigen::Vector3d(0.1, 0.1, 0.1),
                             Eigen::Vector3d(0.6, 0.4, 0.3));
  double log_n = std::log(50.0), ks[3] = {0.5, 0.3, 0.1}, r[3];
  c(&log_n, ks, r);
  EXPECT_NEAR(r[0], 0.0, 1e-12);  // log(1.6) - log(1 + 0.1 + 0.5)
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(r[2], std::log(1.3) - std::log(1.2), 1e-12);
  // The viewer below the surface: no lobe, the residual is the excess over the background.
  const SpecularSampleCost below(LobeShape::kBlinnPhong, n, {{l, 0.0}}, Eigen::Vector3d(0, 0, -1),
                                 Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(0.6, 0.4, 0.3));
  below(&log_n, ks, r);
  EXPECT_NEAR(r[0], std::log(1.6) - std::log(1.1), 1e-12);
}

TEST(SpecularCost, GradientChecks) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, 0.2, 1.0).normalized();
  const Eigen::Vector3d l = Eigen::Vector3d(0.6, 0.1, 0.8).normalized();
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  // Near the peak, 20 deg off it, grazing (viewer at 85 deg), and huge exponents.
  for (LobeShape shape :
       {LobeShape::kPhong, LobeShape::kBlinnPhong, LobeShape::kGgx, LobeShape::kMicrofacet}) {
    for (const Eigen::Vector3d& v :
         {Eigen::Vector3d(-0.55, -0.1, 0.83), Eigen::Vector3d(-0.2, 0.1, 0.97),
          Eigen::Vector3d(-0.99, 0.0, 0.087)}) {
      for (double exponent : {2.0, 100.0, 1e4}) {
        const std::unique_ptr<ceres::CostFunction> cost(SpecularSampleCost::Create(
            shape, n, {{l, 0.0}}, v.normalized(), Eigen::Vector3d(0.1, 0.1, 0.1),
            Eigen::Vector3d(0.4, 0.3, 0.2)));
        const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
        ceres::GradientChecker checker(cost.get(), no_manifolds, nd);
        double log_n = std::log(exponent), ks[3] = {0.5, 0.4, 0.3};
        double* params[] = {&log_n, ks};
        ceres::GradientChecker::ProbeResults results;
        EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << results.error_log;
      }
    }
  }
}

// Under a declared 8-bit sensor (fit/terms.h) a channel observed at 1 is a lower bound: a lobe
// brighter than it costs nothing there, a darker one does; other channels stay two-sided.
TEST(SpecularCost, AClippedChannelOnlyBoundsTheModelFromBelow) {
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ(), l = Eigen::Vector3d(0.6, 0.0, 0.8);
  const Eigen::Vector3d mirror(-0.6, 0.0, 0.8);
  const Eigen::Vector3d observed(1.0, 0.5, 1.0);  // red and blue clipped
  const std::unique_ptr<ceres::CostFunction> cost(SpecularSampleCost::Create(
      LobeShape::kPhong, n, {{l, 0.0}}, mirror, Eigen::Vector3d(0.1, 0.1, 0.1), observed, 1.0));
  double log_n = std::log(50.0), r[3];
  double bright[3] = {3.0, 3.0, 3.0}, dark[3] = {0.2, 0.2, 0.2};
  const double* above[] = {&log_n, bright};
  ASSERT_TRUE(cost->Evaluate(above, r, nullptr));
  EXPECT_EQ(r[0], 0.0);
  EXPECT_LT(r[1], 0.0);  // green is exact: too bright
  EXPECT_EQ(r[2], 0.0);
  const double* below[] = {&log_n, dark};
  ASSERT_TRUE(cost->Evaluate(below, r, nullptr));
  EXPECT_GT(r[0], 0.0);
  EXPECT_GT(r[2], 0.0);
}

// A material of 200 leaves on a sphere cap lit by one point light, seen from a ring of views:
// the joint fit recovers the exponent and colour it was rendered with, for both shapes; a lobe
// broader than kMinMaterialExponent leaves the material diffuse.
class MaterialFitTest : public ::testing::TestWithParam<std::tuple<LobeShape, double>> {};

TEST_P(MaterialFitTest, RecoversTheExponentAndColour) {
  const auto [shape, exponent] = GetParam();
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  LightField lf;
  std::vector<Eigen::Vector3f> pos, normal, bg;
  std::vector<std::vector<PhongLobe>> lobes;
  SceneLight light;
  light.position_m = Eigen::Vector3f(2.0f, -3.0f, 4.0f);
  const Eigen::Vector3d ks(0.6, 0.5, 0.4);
  lf.leaf_offset.push_back(0);
  // The samples store their direction in 16-bit octahedral form, so even the true material leaves
  // residuals: the cost it has on every stored sample bounds the fitted optimum from above (the
  // fit sees a subset, under a Huber loss that is at most the squared residual).
  double rounding_cost = 0.0;
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d n(g(rng), g(rng), std::abs(g(rng)) + 1.0);
    n.normalize();
    const Eigen::Vector3d p = 0.5 * n;
    const Eigen::Vector3d l = light.DirectionFrom(p.cast<float>()).cast<double>();
    const Eigen::Vector3d mirror = 2.0 * n.dot(l) * n - l;
    for (int view = 0; view < 64; ++view) {
      // Views scattered around the mirror direction, some near the peak.
      const Eigen::Vector3d v =
          (mirror + 0.6 * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
      const double f = SpecularFalloff(shape, n.data(), l.data(), v.data(), exponent, 0.0);
      const Eigen::Vector3d exact = Eigen::Vector3d(0.2, 0.1, 0.05) + ks * f;
      lf.samples.emplace_back(exact.cast<float>(), v.cast<float>(), view);
      const Eigen::Vector3d stored_v = lf.samples.back().dir_to_camera().cast<double>();
      const double stored_f =
          SpecularFalloff(shape, n.data(), l.data(), stored_v.data(), exponent, 0.0);
      const Eigen::Vector3d truth_on_stored = Eigen::Vector3d(0.2, 0.1, 0.05) + ks * stored_f;
      for (int c = 0; c < 3; ++c) {
        rounding_cost += 0.5 * std::pow(std::log1p(exact[c]) - std::log1p(truth_on_stored[c]), 2);
      }
    }
    lf.leaf_offset.push_back(lf.samples.size());
    pos.push_back(p.cast<float>());
    normal.push_back(n.cast<float>());
    bg.push_back(Eigen::Vector3f(0.2f, 0.1f, 0.05f));
    PhongLobe start;  // a rough per-point estimate: a third of the exponent, half the colour
    start.exponent = static_cast<float>(exponent / 3.0);
    start.rgb = (0.5 * ks).cast<float>();
    lobes.push_back(i % 4 == 0 ? std::vector<PhongLobe>{start} : std::vector<PhongLobe>{});
  }
  std::vector<uint8_t> visible(200, 1);
  std::vector<SceneLight> lights = {light};
  MaterialFitInput in{pos, normal, bg, visible, lobes, lights};
  std::vector<size_t> leaves(200);
  std::iota(leaves.begin(), leaves.end(), 0);
  MaterialFitOptions o;
  o.shape = shape;
  const MaterialFitResult r = FitMaterial(lf, in, leaves, Eigen::Vector3f(0.2f, 0.1f, 0.05f), o);
  const double phong_equivalent = PhongEquivalentExponent(shape, exponent);
  if (phong_equivalent < kMinMaterialExponent) {
    // So broad a lobe is a diffuse surface's grazing-angle brightening: it stays diffuse.
    EXPECT_FALSE(r.fitted) << r.material.exponent;
    return;
  }
  ASSERT_TRUE(r.fitted);
  EXPECT_NEAR(std::log(r.material.exponent), std::log(exponent), 0.02);
  EXPECT_TRUE(r.material.specular_rgb.isApprox(ks.cast<float>(), 0.02f))
      << r.material.specular_rgb.transpose();
  EXPECT_LT(r.cost_after, rounding_cost + 1e-6 * r.cost_before);
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, MaterialFitTest,
    ::testing::Combine(::testing::Values(LobeShape::kPhong, LobeShape::kBlinnPhong, LobeShape::kGgx,
                                         LobeShape::kMicrofacet),
                       ::testing::Values(3.0, 6.0, 100.0, 3000.0)));

// Leaves a voxel apart on a sphere 5 voxels in radius, each seen at points spread across its
// surfel, rendered with the sphere's normal at each point: across one leaf the normal turns by
// up to 6 degrees. With the normal turned across the surfel (appearance/normal_gradients.h) the
// fit recovers the exponent; with each leaf's one normal, the turn blurs the lobe and the fit
// takes a far broader one.
TEST(MaterialFit, TheNormalTurnedAcrossEachSurfelKeepsASharpExponent) {
  const float voxel = 0.02f, radius = 5 * voxel;
  const double exponent = 2000.0;
  const Eigen::Vector3d ks(1.0, 1.0, 1.0), bg_d(0.1, 0.1, 0.1);
  SceneLight sun;
  sun.type = LightType::kDirectional;
  sun.direction = Eigen::Vector3f(0.0f, 0.0f, 1.0f);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> along(-0.5f * voxel, 0.5f * voxel);
  std::normal_distribution<double> g(0.0, 1.0);
  LightField lf;
  lf.leaf_offset.push_back(0);
  std::vector<Eigen::Vector3f> pos, normal, bg;
  std::vector<uint16_t> group;
  std::vector<std::vector<PhongLobe>> lobes;
  Surfels surfels(voxel);
  for (int i = -3; i <= 3; ++i) {
    for (int j = -3; j <= 3; ++j) {
      const Eigen::Vector3f leaf_n =
          Eigen::Vector3f(i * voxel / radius, j * voxel / radius, 1.0f).normalized();
      const Eigen::Vector3f p = radius * leaf_n;  // the sphere is centred on the origin
      surfels.Add({leaf_n, 0, Eigen::Vector4f(-0.6f, 0.6f, -0.6f, 0.6f) * voxel});
      const TangentBasis b = surfels.basis(surfels.size() - 1);
      for (int k = 0; k < 60; ++k) {
        const Eigen::Vector2f uv(along(rng), along(rng));
        const Eigen::Vector3d true_n =
            (p + b.u * uv.x() + b.v * uv.y()).normalized().cast<double>();
        const Eigen::Vector3d l = sun.direction.cast<double>();
        const Eigen::Vector3d mirror = 2.0 * true_n.dot(l) * true_n - l;
        const Eigen::Vector3d v =
            (mirror + 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
        const double f =
            SpecularFalloff(LobeShape::kPhong, true_n.data(), l.data(), v.data(), exponent, 0.0);
        lf.samples.emplace_back((bg_d + ks * f).cast<float>(), v.cast<float>(), k);
        lf.samples.back().set_uv_m(uv);
      }
      lf.leaf_offset.push_back(lf.samples.size());
      pos.push_back(p);
      normal.push_back(leaf_n);
      bg.push_back(bg_d.cast<float>());
      group.push_back(0);
      PhongLobe start;
      start.exponent = 300.0f;
      start.rgb = Eigen::Vector3f::Constant(0.5f);
      lobes.push_back({start});
    }
  }
  std::vector<uint8_t> visible(pos.size(), 1);
  std::vector<SceneLight> lights = {sun};
  std::vector<size_t> leaves(pos.size());
  std::iota(leaves.begin(), leaves.end(), 0);
  MaterialFitOptions o;
  o.shape = LobeShape::kPhong;
  const MaterialFitInput flat{pos, normal, bg, visible, lobes, lights};
  const NormalGradients turned(pos, normal, group, voxel);
  MaterialFitInput curved = flat;
  curved.normal_gradients = &turned;
  curved.surfels = &surfels;
  const MaterialFitResult with = FitMaterial(lf, curved, leaves, bg[0], o);
  const MaterialFitResult without = FitMaterial(lf, flat, leaves, bg[0], o);
  ASSERT_TRUE(with.fitted);
  ASSERT_TRUE(without.fitted);
  // Measured: 2000.09 with the turned normals (the samples are exact), 20.5 without them.
  EXPECT_NEAR(std::log(with.material.exponent), std::log(exponent), 0.01);
  EXPECT_LT(without.material.exponent, 0.1 * exponent);
}

TEST(MaterialFit, NoPerPointLobesMeansADiffuseMaterial) {
  LightField lf;
  lf.leaf_offset = {0, 0};
  std::vector<Eigen::Vector3f> pos(1), normal(1, Eigen::Vector3f::UnitZ()), bg(1);
  std::vector<std::vector<PhongLobe>> lobes(1);
  std::vector<uint8_t> visible(1, 1);
  std::vector<SceneLight> lights(1);
  MaterialFitInput in{pos, normal, bg, visible, lobes, lights};
  const std::vector<size_t> leaves = {0};
  const MaterialFitResult r = FitMaterial(lf, in, leaves, Eigen::Vector3f::Zero(), {});
  EXPECT_FALSE(r.fitted);
  EXPECT_FALSE(r.material.specular());
}

}  // namespace
}  // namespace lumitree
