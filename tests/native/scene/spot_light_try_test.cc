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

// A matte floor 8 m across, two materials, lit by light from elsewhere (0.002 of the albedo)
// and the lights of `lights` (a spot's as its cone's share gives it), each at 30 times the
// Lambert falloff; a leaf darker than MaterialOptions::min_brightness is in no material.
struct Floor {
  std::vector<Eigen::Vector3f> position, normal, background;
  std::vector<uint16_t> material;
};

Floor LitFloor(const std::vector<SceneLight>& lights) {
  Floor f;
  for (int i = 0; i < 80; ++i) {
    for (int j = 0; j < 80; ++j) {
      const Eigen::Vector3d p(-4.0 + i / 10.0, -4.0 + j / 10.0, 0.0);
      const uint16_t m = (i / 10) % 3 == 1 ? 1 : 0;
      const Eigen::Vector3d albedo =
          m == 1 ? Eigen::Vector3d(0.6, 0.1, 0.1) : Eigen::Vector3d(0.5, 0.5, 0.5);
      Eigen::Vector3d rgb = 0.002 * albedo;
      for (const SceneLight& l : lights) {
        const Eigen::Vector3d d = l.position_m.cast<double>() - p;
        rgb += 30.0 * albedo * d.z() / std::pow(d.norm(), 3) * l.SpotShareTowards(p.cast<float>());
      }
      f.position.push_back(p.cast<float>());
      f.normal.push_back(Eigen::Vector3f::UnitZ());
      f.background.push_back(rgb.cast<float>());
      f.material.push_back(rgb.maxCoeff() < 2e-3 ? kNoMaterialIndex : m);
    }
  }
  return f;
}

// spot_light's spot: hung high to one side, aimed at the floor's centre, a 50-degree cone with
// Blender's blend 0.15.
SceneLight SpotLightsSpot() {
  SceneLight s;
  s.type = LightType::kSpot;
  s.position_m = Eigen::Vector3f(-1.8f, -1.6f, 3.6f);
  s.direction = (-s.position_m).normalized();
  s.spot_cos_half_angle = static_cast<float>(std::cos(25.0 * kDeg));
  s.spot_blend = 0.15f;
  return s;
}

// Each light of `truth` as the highlights would give it: a point light 2% of its distance off.
std::vector<SceneLight> AsHighlightsGiveThem(const std::vector<SceneLight>& truth) {
  std::vector<SceneLight> lights(truth.size());
  for (size_t k = 0; k < truth.size(); ++k) {
    const Eigen::Vector3f t = truth[k].position_m;
    lights[k].position_m = t + 0.02f * t.norm() * Eigen::Vector3f(0.6f, -0.48f, 0.64f);
  }
  return lights;
}

// The floor `truth` lights, fitted from the point lights the highlights would give: the point
// fit (`as_points`), then the area and spot tries.
struct FloorFit {
  ShadingFitResult as_points, tried;
};

FloorFit FitFloor(const std::vector<SceneLight>& truth) {
  const Floor floor = LitFloor(truth);
  const std::vector<uint8_t> visible(floor.position.size(), (1u << truth.size()) - 1);
  const std::vector<SceneLight> lights = AsHighlightsGiveThem(truth);
  const ShadingFitOptions o;
  const std::vector<size_t> leaves = ShadingLeaves(floor.material, 2, o);
  const ShadingFitInput in{floor.position, floor.normal, floor.background,
                           floor.material, visible,      lights};
  FloorFit f;
  f.as_points = FitLightsToShading(in, leaves, o);
  f.tried = TrySpotLights(in, leaves, o, TryAreaLights(in, leaves, o, f.as_points));
  return f;
}

// Light k of the fit is the true spot: its cost a thousandth of the point fit's or less, the
// light within 0.5% of its distance, its axis within 0.5 degrees, its half-angle within 0.1.
void ExpectSpotFound(const FloorFit& f, size_t k, const SceneLight& truth) {
  ASSERT_TRUE(f.as_points.fitted && f.tried.fitted);
  ASSERT_EQ(f.tried.lights[k].type, LightType::kSpot);
  EXPECT_EQ(f.tried.cost_before, f.as_points.cost_before);
  const SceneLight& s = f.tried.lights[k];
  const Eigen::Vector3d truth_m = truth.position_m.cast<double>();
  EXPECT_LT(f.tried.cost_after, 1e-3 * f.as_points.cost_after);
  EXPECT_LT((s.position_m.cast<double>() - truth_m).norm(), 0.005 * truth_m.norm());
  EXPECT_GT(s.direction.dot(truth.direction), std::cos(0.5 * kDeg));
  EXPECT_NEAR(std::acos(static_cast<double>(s.spot_cos_half_angle)) / kDeg, 25.0, 0.1);
  EXPECT_NEAR(s.spot_blend, truth.spot_blend, 0.01);
}

// Started as the point light the highlights give, the point and area fits explain a spot's lit
// ellipse poorly; the spot fit puts the light back with its cone. Measured: 3e-12 of the point
// fit's cost (the backgrounds are exact), the light 3e-8 of its distance off, its axis 0.014
// degrees off, its half-angle and blend the truth's to 1e-4. A point light's floor keeps its
// point light.
TEST(SpotLightTry, ASpotsFloorMakesItASpotLightAndAPointsDoesNot) {
  const SceneLight truth = SpotLightsSpot();
  ExpectSpotFound(FitFloor({truth}), 0, truth);
  SceneLight point = truth;
  point.type = LightType::kPoint;
  const FloorFit p = FitFloor({point});
  ASSERT_TRUE(p.tried.fitted);
  EXPECT_EQ(p.tried.lights[0].type, LightType::kPoint);
}

// The same spot in a lit room: a point light on the other side lights the floor beyond the
// spot's rim, so the leaves the screen counts as the spot's reach far past its cone (the first
// screen, which scanned only 5 degrees about that guess, kept two point lights). The spot is
// found with its cone, and the fill light stays a point light within 0.5% of its distance.
// Measured: 3e-11 of the point fits' cost, the spot 2e-7 of its distance off, its axis, cone and
// blend and the fill light the truth's to float precision.
TEST(SpotLightTry, ASpotUnderASecondLightIsFoundByItsRim) {
  SceneLight fill;
  fill.position_m = Eigen::Vector3f(2.2f, 1.8f, 3.2f);
  const FloorFit f = FitFloor({SpotLightsSpot(), fill});
  ExpectSpotFound(f, 0, SpotLightsSpot());
  EXPECT_EQ(f.tried.lights[1].type, LightType::kPoint);
  EXPECT_LT((f.tried.lights[1].position_m - fill.position_m).norm(),
            0.005 * fill.position_m.norm());
}

}  // namespace
}  // namespace lumitree
