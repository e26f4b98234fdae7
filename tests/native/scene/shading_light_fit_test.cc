#include "scene/shading_light_fit.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "scene/materials.h"

namespace lumitree {
namespace {

// The cost's derivatives against central differences: a leaf lit head-on, one lit at a grazing
// 85 degrees, and one lit by a point light and a directional one together.
TEST(ShadingCost, GradientChecks) {
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  struct Case {
    Eigen::Vector3d normal;
    std::array<double, 3> light_m;
  };
  for (const Case& c : {Case{Eigen::Vector3d::UnitZ(), {0.1, -0.2, 3.0}},
                        Case{Eigen::Vector3d::UnitZ(), {3.0, 0.0, 0.2625}},  // 85 deg
                        Case{Eigen::Vector3d(0.3, 0.1, 1.0).normalized(), {2.0, -3.0, 4.0}}}) {
    ShadingCost cost;
    cost.position_m = Eigen::Vector3d(0.2, 0.1, 0.0);
    cost.normal = c.normal;
    cost.background_rgb = Eigen::Vector3d(0.3, 0.2, 0.1);
    cost.point_light = {0, -1};
    cost.fixed_cosine = {0.0, 0.6};
    cost.visible = {true, true};
    const std::unique_ptr<ceres::CostFunction> f(ShadingCost::Create(cost, 1));
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(f.get(), no_manifolds, nd);
    double coefficient[9] = {0.01, 0.02, 0.03, 4.0, 3.0, 2.0, 0.1, 0.2, 0.3};
    std::array<double, 3> light_m = c.light_m;
    double* params[] = {coefficient, light_m.data()};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << results.error_log;
  }
}

// A matte floor 4 m across, two materials (grey and a red stripe), lit by two point lights and
// light from elsewhere; the backgrounds are the exact Lambertian shading, with a few leaves
// textured far off it. Started 10% of their distance off (as the highlights leave them), the
// fit puts both lights back.
TEST(ShadingLightFit, RecoversPointLightsFromAFloorsFalloff) {
  const std::vector<Eigen::Vector3d> truth_m = {{1.5, 1.0, 2.5}, {-1.0, -1.5, 3.0}};
  const Eigen::Vector3d power[2] = {{6.0, 6.0, 6.0}, {5.0, 4.0, 3.0}};
  std::vector<Eigen::Vector3f> position, normal, bg;
  std::vector<uint16_t> material;
  std::vector<uint8_t> visible;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 60; ++j) {
      const Eigen::Vector3d p(-2.0 + i / 15.0, -2.0 + j / 15.0, 0.0);
      const uint16_t m = (i / 10) % 3 == 1 ? 1 : 0;
      const Eigen::Vector3d albedo =
          m == 1 ? Eigen::Vector3d(0.6, 0.1, 0.1) : Eigen::Vector3d(0.5, 0.5, 0.5);
      Eigen::Vector3d rgb = 0.02 * albedo;  // light from elsewhere
      for (int k = 0; k < 2; ++k) {
        const Eigen::Vector3d d = truth_m[k] - p;
        rgb += albedo.cwiseProduct(power[k]) * d.z() / std::pow(d.norm(), 3);
      }
      if (u(rng) < 0.03) rgb *= 3.0;  // a stray texture: the Huber loss must shrug it off
      position.push_back(p.cast<float>());
      normal.push_back(Eigen::Vector3f::UnitZ());
      bg.push_back(rgb.cast<float>());
      material.push_back(m);
      visible.push_back(3);
    }
  }
  std::vector<SceneLight> lights(2);
  for (int k = 0; k < 2; ++k) {
    lights[k].position_m =
        (truth_m[k] + 0.1 * truth_m[k].norm() * Eigen::Vector3d(0.6, -0.48, 0.64))
            .cast<float>();  // 10% of the distance off
  }
  ShadingFitOptions o;
  const std::vector<size_t> leaves = ShadingLeaves(material, 2, o);
  ASSERT_EQ(leaves.size(), position.size());
  const ShadingFitInput in{position, normal, bg, material, visible, lights};
  const ShadingFitResult r = FitLightsToShading(in, leaves, o);
  ASSERT_TRUE(r.fitted);
  // Measured: 2.70 against 3.75; what is left is mostly the textured leaves' (Huber's linear
  // part), which also pull the lights a little: 0.06% and 0.61% of their distance off.
  EXPECT_LT(r.cost_after, 0.8 * r.cost_before);
  for (int k = 0; k < 2; ++k) {
    const double error = (r.lights[k].position_m.cast<double>() - truth_m[k]).norm();
    EXPECT_LT(error, 0.02 * truth_m[k].norm()) << k;
  }
}

// Materials below min_material_leaves say too little; the others are taken in an even stride.
TEST(ShadingLightFit, LeavesOfLargeMaterialsInAStride) {
  std::vector<uint16_t> material(1000, 0);
  for (size_t i = 0; i < 100; ++i) material[i] = 1;
  material[500] = kNoMaterialIndex;
  ShadingFitOptions o;
  o.min_material_leaves = 200;
  o.max_leaves = 300;
  const std::vector<size_t> leaves = ShadingLeaves(material, 2, o);
  EXPECT_LE(leaves.size(), 300u);
  EXPECT_GE(leaves.size(), 290u);
  for (size_t i : leaves) {
    EXPECT_EQ(material[i], 0u);
  }
  EXPECT_TRUE(std::is_sorted(leaves.begin(), leaves.end()));
}

}  // namespace
}  // namespace lumitree
