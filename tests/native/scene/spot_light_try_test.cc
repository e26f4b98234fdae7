#include "scene/spot_light_try.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <memory>

#include "appearance/spot_cone.h"
#include "scene/area_light_try.h"
#include "scene/materials.h"

namespace lumitree {
namespace {

constexpr double kDeg = M_PI / 180.0;

// ShadingCost's derivatives with its light a spot (position, axis and cone free) against
// central differences, on a leaf in the cone's rim, one inside it and one lit at a grazing 80
// degrees; and its value against the cone share written out.
TEST(ShadingCost, GradientChecksWithASpotLight) {
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  const std::array<double, 3> light_m = {0.0, 0.0, 3.0};
  const double cos_half = std::cos(25.0 * kDeg), blend = 0.3;  // the rim from 20.8 to 25 deg
  struct Case {
    Eigen::Vector3d leaf_m, normal;
    double off_axis_deg;
  };
  for (const Case& c :
       {Case{{0.2, 0.1, 0.0}, Eigen::Vector3d::UnitZ(), 23.0},
        Case{{0.2, 0.1, 0.0}, Eigen::Vector3d::UnitZ(), 10.0},
        Case{{0.2, 0.1, 0.0},
             Eigen::AngleAxisd(80.0 * kDeg, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitZ(),
             12.0}}) {
    ShadingCost cost;
    cost.position_m = c.leaf_m;
    cost.normal = c.normal;
    cost.background_rgb = Eigen::Vector3d(0.3, 0.2, 0.1);
    cost.point_light = {0, -1};
    cost.spot_light = {0, -1};
    cost.fixed_cosine = {0.0, 0.6};
    cost.visible = {true, true};
    const std::unique_ptr<ceres::CostFunction> f(ShadingCost::Create(cost));
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(f.get(), no_manifolds, nd);
    double coefficient[9] = {0.01, 0.02, 0.03, 4.0, 3.0, 2.0, 0.1, 0.2, 0.3};
    std::array<double, 3> position = light_m;
    const Eigen::Vector3d light(light_m[0], light_m[1], light_m[2]);
    const Eigen::Vector3d to_leaf = (c.leaf_m - light).normalized();
    const Eigen::Vector3d a =
        Eigen::AngleAxisd(c.off_axis_deg * kDeg, Eigen::Vector3d::UnitX()) * to_leaf;
    std::array<double, 3> axis = {a.x(), a.y(), a.z()};
    std::array<double, 2> cone = {cos_half, blend};
    double* params[] = {coefficient, position.data(), axis.data(), cone.data()};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << c.off_axis_deg << results.error_log;
    double r[3];
    ASSERT_TRUE(f->Evaluate(params, r, nullptr));
    const Eigen::Vector3d d = light - c.leaf_m;
    const double falloff = std::max(0.0, c.normal.dot(d)) / std::pow(d.norm(), 3) *
                           SpotConeShare(a.dot(to_leaf), cos_half, blend);
    EXPECT_NEAR(r[0], 0.01 + 4.0 * falloff + 0.1 * 0.6 - 0.3, 1e-12) << c.off_axis_deg;
  }
}

// A matte floor 8 m across, two materials, lit by a spot hung high to one side and aimed at the
// floor's centre (a 50-degree cone, Blender's blend 0.15), nearly nothing else: beyond the cone
// the floor is too dark to be in a material, as in spot_light's capture. Started as the point
// light the highlights give (2% of its distance off), the point and area fits explain the lit
// ellipse poorly; the spot fit puts the light back with its cone. A point light's floor keeps
// its point light.
TEST(SpotLightTry, ASpotsFloorMakesItASpotLightAndAPointsDoesNot) {
  const Eigen::Vector3d truth_m(-1.8, -1.6, 3.6);
  const Eigen::Vector3d axis = (Eigen::Vector3d(0.0, 0.0, 0.0) - truth_m).normalized();
  const double cos_half = std::cos(25.0 * kDeg), blend = 0.15;
  std::vector<Eigen::Vector3f> position, normal, bg_spot, bg_point;
  std::vector<uint16_t> spot_material, point_material;
  for (int i = 0; i < 80; ++i) {
    for (int j = 0; j < 80; ++j) {
      const Eigen::Vector3d p(-4.0 + i / 10.0, -4.0 + j / 10.0, 0.0);
      const uint16_t m = (i / 10) % 3 == 1 ? 1 : 0;
      const Eigen::Vector3d albedo =
          m == 1 ? Eigen::Vector3d(0.6, 0.1, 0.1) : Eigen::Vector3d(0.5, 0.5, 0.5);
      const Eigen::Vector3d d = truth_m - p;
      const double lambert = d.z() / std::pow(d.norm(), 3);
      const double share = SpotConeShare(-axis.dot(d) / d.norm(), cos_half, blend);
      const Eigen::Vector3d spot = 0.002 * albedo + 30.0 * albedo * lambert * share;
      position.push_back(p.cast<float>());
      normal.push_back(Eigen::Vector3f::UnitZ());
      bg_spot.push_back(spot.cast<float>());
      bg_point.push_back((0.002 * albedo + 30.0 * albedo * lambert).cast<float>());
      // MaterialOptions::min_brightness: darker leaves are in no material.
      spot_material.push_back(spot.maxCoeff() < 2e-3 ? kNoMaterialIndex : m);
      point_material.push_back(m);
    }
  }
  const std::vector<uint8_t> visible(position.size(), 1);
  std::vector<SceneLight> lights(1);
  lights[0].position_m =
      (truth_m + 0.02 * truth_m.norm() * Eigen::Vector3d(0.6, -0.48, 0.64)).cast<float>();
  ShadingFitOptions o;
  const std::vector<size_t> leaves = ShadingLeaves(spot_material, 2, o);
  const ShadingFitInput spot_in{position, normal, bg_spot, spot_material, visible, lights};
  const ShadingFitResult as_point = FitLightsToShading(spot_in, leaves, o);
  ASSERT_TRUE(as_point.fitted);
  const ShadingFitResult r =
      TrySpotLights(spot_in, leaves, o, TryAreaLights(spot_in, leaves, o, as_point));
  ASSERT_TRUE(r.fitted);
  ASSERT_EQ(r.lights[0].type, LightType::kSpot);
  EXPECT_EQ(r.cost_before, as_point.cost_before);
  const SceneLight& s = r.lights[0];
  // Measured: 3e-12 of the point fit's cost (the backgrounds are exact), the light 3e-8 of its
  // distance off, its axis 0.014 degrees off, its half-angle and blend the truth's to 1e-4.
  EXPECT_LT(r.cost_after, 1e-3 * as_point.cost_after);
  EXPECT_LT((s.position_m.cast<double>() - truth_m).norm(), 0.005 * truth_m.norm());
  EXPECT_GT(s.direction.cast<double>().dot(axis), std::cos(0.5 * kDeg));
  EXPECT_NEAR(std::acos(static_cast<double>(s.spot_cos_half_angle)) / kDeg, 25.0, 0.1);
  EXPECT_NEAR(s.spot_blend, blend, 0.01);
  const std::vector<size_t> all = ShadingLeaves(point_material, 2, o);
  const ShadingFitInput point_in{position, normal, bg_point, point_material, visible, lights};
  const ShadingFitResult point_fit = FitLightsToShading(point_in, all, o);
  const ShadingFitResult p = TrySpotLights(point_in, all, o, point_fit);
  ASSERT_TRUE(p.fitted);
  EXPECT_EQ(p.lights[0].type, LightType::kPoint);
}

}  // namespace
}  // namespace lumitree
