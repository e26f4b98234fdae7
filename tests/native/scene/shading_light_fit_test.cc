#include "scene/shading_light_fit.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <random>

#include "scene/area_light_try.h"
#include "scene/materials.h"

namespace lumitree {
namespace {

// A leaf at (0.2, 0.1, 0) seeing light 0 (a point light, its position a parameter) and light 1
// (a directional one, its fixed cosine 0.6).
ShadingCost LeafUnderALightAndASun(const Eigen::Vector3d& normal) {
  ShadingCost cost;
  cost.position_m = Eigen::Vector3d(0.2, 0.1, 0.0);
  cost.normal = normal;
  cost.background_rgb = Eigen::Vector3d(0.3, 0.2, 0.1);
  cost.point_light = {0, -1};
  cost.fixed_cosine = {0.0, 0.6};
  cost.visible = {true, true};
  return cost;
}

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
    const ShadingCost cost = LeafUnderALightAndASun(c.normal);
    const std::unique_ptr<ceres::CostFunction> f(ShadingCost::Create(cost));
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(f.get(), no_manifolds, nd);
    double coefficient[9] = {0.01, 0.02, 0.03, 4.0, 3.0, 2.0, 0.1, 0.2, 0.3};
    std::array<double, 3> light_m = c.light_m;
    double* params[] = {coefficient, light_m.data()};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << results.error_log;
  }
}

// The same with the point light an area light: the derivatives in its normal too, on a leaf it
// faces 30 degrees off axis and on one at a grazing 80 degrees off it.
TEST(ShadingCost, GradientChecksWithAnAreaLight) {
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  const std::array<double, 3> light_m = {0.0, 0.0, 3.0};
  for (double off_deg : {30.0, 80.0}) {
    ShadingCost cost = LeafUnderALightAndASun(Eigen::Vector3d(0.1, 0.0, 1.0).normalized());
    cost.area_light = {0, -1};
    const std::unique_ptr<ceres::CostFunction> f(ShadingCost::Create(cost));
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(f.get(), no_manifolds, nd);
    double coefficient[9] = {0.01, 0.02, 0.03, 4.0, 3.0, 2.0, 0.1, 0.2, 0.3};
    std::array<double, 3> position = light_m;
    const Eigen::Vector3d to_leaf =
        (cost.position_m - Eigen::Vector3d(light_m[0], light_m[1], light_m[2])).normalized();
    const Eigen::Vector3d m =
        Eigen::AngleAxisd(off_deg * M_PI / 180.0, Eigen::Vector3d::UnitX()) * to_leaf;
    std::array<double, 3> normal = {m.x(), m.y(), m.z()};
    double* params[] = {coefficient, position.data(), normal.data()};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << off_deg << ": " << results.error_log;
    double r[3];
    ASSERT_TRUE(f->Evaluate(params, r, nullptr));
    // The falloff is (n . d) (m . to_leaf) / |d|^3: 4 times it plus 0.01, less the background.
    const Eigen::Vector3d d = Eigen::Vector3d(light_m[0], light_m[1], light_m[2]) - cost.position_m;
    const double falloff = cost.normal.dot(d) * m.dot(to_leaf) / std::pow(d.norm(), 3);
    EXPECT_NEAR(r[0], 0.01 + 4.0 * falloff + 0.1 * 0.6 - 0.3, 1e-12);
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

// A floor 8 m across of two materials lit by one area light, hung to the side and tilted 20
// degrees from straight down towards the floor's centre, so the floor darkens away from where it
// faces as well as with distance. Started as the point light the highlights give (2% of its
// distance off; area_light's highlights place it 1.2-1.3% off at 64 and 128 px), the point fit
// explains that less well than the area light the screen finds, and the fit then puts the light
// back and turns its normal to the truth. A point light's floor keeps its point light.
TEST(ShadingLightFit, AnAreaLightsFloorMakesItAnAreaLightAndAPointsDoesNot) {
  const Eigen::Vector3d truth_m(-2.0, -1.5, 2.5), centre(0.0, 0.0, 0.0);
  const Eigen::Vector3d down = (centre - truth_m).normalized();
  const Eigen::Vector3d facing =
      Eigen::AngleAxisd(-0.35, down.cross(Eigen::Vector3d::UnitZ()).normalized()) * down;
  std::vector<Eigen::Vector3f> position, normal, bg_area, bg_point;
  std::vector<uint16_t> material;
  for (int i = 0; i < 80; ++i) {
    for (int j = 0; j < 80; ++j) {
      const Eigen::Vector3d p(-4.0 + i / 10.0, -4.0 + j / 10.0, 0.0);
      const uint16_t m = (i / 10) % 3 == 1 ? 1 : 0;
      const Eigen::Vector3d albedo =
          m == 1 ? Eigen::Vector3d(0.6, 0.1, 0.1) : Eigen::Vector3d(0.5, 0.5, 0.5);
      const Eigen::Vector3d d = truth_m - p;
      const double lambert = d.z() / std::pow(d.norm(), 3);
      const double emitted = std::max(0.0, -facing.dot(d) / d.norm());
      position.push_back(p.cast<float>());
      normal.push_back(Eigen::Vector3f::UnitZ());
      bg_area.push_back((0.02 * albedo + 12.0 * albedo * lambert * emitted).cast<float>());
      bg_point.push_back((0.02 * albedo + 6.0 * albedo * lambert).cast<float>());
      material.push_back(m);
    }
  }
  const std::vector<uint8_t> visible(position.size(), 1);
  std::vector<SceneLight> lights(1);
  lights[0].position_m =
      (truth_m + 0.02 * truth_m.norm() * Eigen::Vector3d(0.6, -0.48, 0.64)).cast<float>();
  ShadingFitOptions o;
  const std::vector<size_t> leaves = ShadingLeaves(material, 2, o);
  const ShadingFitInput area_in{position, normal, bg_area, material, visible, lights};
  const ShadingFitResult as_point = FitLightsToShading(area_in, leaves, o);
  ASSERT_TRUE(as_point.fitted);
  const ShadingFitResult r = TryAreaLights(area_in, leaves, o, as_point);
  ASSERT_TRUE(r.fitted);
  ASSERT_EQ(r.lights[0].type, LightType::kArea);
  EXPECT_EQ(r.cost_before, as_point.cost_before);
  // Measured: the area fit's cost is 1e-12 of the point fit's (the backgrounds are exact), the
  // light on the truth to a float's precision and its normal 0.008 degrees off.
  EXPECT_LT(r.cost_after, 1e-3 * as_point.cost_after);
  EXPECT_LT((r.lights[0].position_m.cast<double>() - truth_m).norm(), 0.005 * truth_m.norm());
  EXPECT_GT(r.lights[0].direction.cast<double>().dot(facing), std::cos(0.5 * M_PI / 180.0));
  // Without the screen, as for the shading search's lights, the same.
  const ShadingFitResult unscreened =
      TryAreaLights(area_in, leaves, o, as_point, {.screen = false});
  ASSERT_EQ(unscreened.lights[0].type, LightType::kArea);
  EXPECT_LT(unscreened.cost_after, 1e-3 * as_point.cost_after);
  const ShadingFitInput point_in{position, normal, bg_point, material, visible, lights};
  const ShadingFitResult point_fit = FitLightsToShading(point_in, leaves, o);
  for (bool screen : {true, false}) {
    const ShadingFitResult p = TryAreaLights(point_in, leaves, o, point_fit, {.screen = screen});
    ASSERT_TRUE(p.fitted);
    EXPECT_EQ(p.lights[0].type, LightType::kPoint) << screen;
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
