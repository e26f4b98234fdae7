#include "scene/light_estimate.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "scene/light_cost.h"

namespace lumitree {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Leaves on the upper halves of a few unit-scale spheres, and the lobes a per-point fit gives
// them for each light: centred on the light's mirror direction about the normal, shifted
// towards grazing as rendered microfacet lobes are (kOffSpecularShare * tan(theta) / n, which
// RaysFromLobes takes back), the centre perturbed by `centre_noise_deg` and the normal by
// `normal_noise_deg`.
struct Scene {
  std::vector<Eigen::Vector3f> position, normal;
  std::vector<std::vector<PhongLobe>> lobes;
  Eigen::AlignedBox3d box;
};

// Standard normals scaled by sigma: std::normal_distribution requires a positive standard
// deviation, and the noise-free scenes ask for 0.
Eigen::Vector3d Perturb(const Eigen::Vector3d& v, double sigma_deg, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const double sigma = sigma_deg * kDeg;
  const Eigen::Vector3d a = v.unitOrthogonal(), b = v.cross(a);
  const double da = sigma * g(rng), db = sigma * g(rng);
  return (v + da * a + db * b).normalized();
}

Scene MakeScene(const std::vector<Eigen::Vector3d>& point_lights, double centre_noise_deg,
                double normal_noise_deg, size_t leaves = 3000, uint32_t seed = 11,
                const std::vector<Eigen::Vector3d>& directional = {}, int spheres = 4) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<int> which(0, 3), sphere(0, spheres - 1);
  Scene s;
  for (size_t i = 0; i < leaves; ++i) {
    Eigen::Vector3d n(g(rng), g(rng), std::abs(g(rng)));
    n.normalize();
    const Eigen::Vector3d centre(-1.5 + sphere(rng), 0.0, 0.4);
    const Eigen::Vector3d p = centre + 0.4 * n;
    std::vector<PhongLobe> lobes;
    std::vector<Eigen::Vector3d> to_light;
    for (const auto& l : point_lights) to_light.push_back((l - p).normalized());
    for (const auto& d : directional) to_light.push_back(d.normalized());
    for (const auto& l : to_light) {
      if (n.dot(l) < 0.2) continue;  // the light does not reach this side
      // Only some leaves show a highlight to the ring's cameras: keep one in four.
      if (which(rng) != 0) continue;
      PhongLobe lobe;
      lobe.exponent = 50.0f;
      const Eigen::Vector3d mirror = Reflect(l, n);
      const double cos_t = n.dot(mirror), theta = std::acos(cos_t);
      const Eigen::Vector3d tangent = (mirror - cos_t * n).normalized();
      const double shifted =
          std::min(theta + kOffSpecularShare * std::tan(theta) / lobe.exponent, M_PI / 2 - 0.01);
      const Eigen::Vector3d peak =
          tangent.allFinite() ? Eigen::Vector3d(std::cos(shifted) * n + std::sin(shifted) * tangent)
                              : mirror;
      lobe.centre_dir = Perturb(peak, centre_noise_deg, rng).cast<float>();
      lobe.rgb = Eigen::Vector3f(0.5f, 0.5f, 0.5f);
      lobes.push_back(lobe);
    }
    s.position.push_back(p.cast<float>());
    s.normal.push_back(Perturb(n, normal_noise_deg, rng).cast<float>());
    s.lobes.push_back(lobes);
    s.box.extend(p);
  }
  return s;
}

LightEstimate Estimate(const Scene& s, LightEstimateOptions o = {}) {
  const auto rays = RaysFromLobes(s.position, s.normal, s.lobes);
  return EstimateLights(rays, s.box, o);
}

double RelativeError(const EstimatedLight& e, const Eigen::Vector3d& truth, const Scene& s) {
  return (e.position_m - truth).norm() / (truth - s.box.center()).norm();
}

TEST(LightEstimate, OnePointLightWithinFivePercentOfItsDistance) {
  const Eigen::Vector3d light(2.0, -3.0, 4.0);  // glossy_spheres' key light
  const Scene s = MakeScene({light}, 2.0, 1.0);
  const LightEstimate e = Estimate(s);
  ASSERT_EQ(e.lights.size(), 1u);
  EXPECT_EQ(e.lights[0].type, LightType::kPoint);
  // Measured: 1.7% with 2 deg of centre noise and 1 deg of normal noise (423 rays, median
  // 2.8 deg off the light); the goal is 5%.
  EXPECT_LT(RelativeError(e.lights[0], light, s), 0.04);
  EXPECT_GT(e.lights[0].rays, 100u);
}

TEST(LightEstimate, TwoLightsAreTwo) {
  const Eigen::Vector3d a(2.0, -3.0, 4.0), b(-3.0, 2.0, 3.0);
  const Scene s = MakeScene({a, b}, 2.0, 1.0);
  const LightEstimate e = Estimate(s);
  ASSERT_EQ(e.lights.size(), 2u);
  for (const auto& truth : {a, b}) {
    double best = 1e9;
    for (const auto& l : e.lights) best = std::min(best, RelativeError(l, truth, s));
    EXPECT_LT(best, 0.03);  // measured 0.5% and 0.4%
  }
}

TEST(LightEstimate, AVeryDistantLightIsDirectional) {
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, 1.0, 2.0).normalized();
  const Scene s = MakeScene({}, 1.0, 0.5, 3000, 11, {dir});
  const LightEstimate e = Estimate(s);
  ASSERT_EQ(e.lights.size(), 1u);
  EXPECT_EQ(e.lights[0].type, LightType::kDirectional);
  // Measured: 0.12 deg.
  EXPECT_LT(std::acos(std::min(1.0, e.lights[0].direction.dot(dir))) / kDeg, 0.5);
}

TEST(LightEstimate, ALightSeenOnOneSphereIsMostOftenAPoint) {
  // One sphere 0.8 m across fixes the light's direction but hardly its distance: its few, vague
  // rays (6 deg of noise, 200 leaves) are nearly parallel, and a directional light can fit them
  // as well as the point that cast them.
  const Eigen::Vector3d light(3.0, 0.0, 3.4);
  int found = 0, directional = 0;
  for (uint32_t seed = 0; seed < 100; ++seed) {
    const Scene s = MakeScene({light}, 6.0, 3.0, 200, seed, {}, 1);
    const LightEstimate e = Estimate(s);
    ASSERT_LE(e.lights.size(), 1u) << seed;
    found += static_cast<int>(e.lights.size());
    for (const EstimatedLight& l : e.lights) directional += l.type == LightType::kDirectional;
  }
  // Measured: 96 of the 100 seeds find the light. 25 of those come out directional, because
  // the point refined from two scene radii out drifts past directional_distance; without
  // PreferPoint, 31 do.
  EXPECT_GE(found, 90);
  EXPECT_LE(directional, 27);
}

TEST(LightEstimate, ALightBehindTheRingIsStillAPoint) {
  // 20 m away, beyond the 6 m camera ring but within 20 scene radii.
  const Eigen::Vector3d light(12.0, -12.0, 10.0);
  const Scene s = MakeScene({light}, 1.0, 0.5, 8000);
  const LightEstimate e = Estimate(s);
  ASSERT_EQ(e.lights.size(), 1u);
  EXPECT_EQ(e.lights[0].type, LightType::kPoint);
  // A far light is poorly conditioned along the line of sight: the scene spans only a few
  // degrees from it. Measured 4.4% from 390 rays (3000 leaves), 1.9% from 1111 rays
  // (8000 leaves, used here).
  EXPECT_LT(RelativeError(e.lights[0], light, s), 0.05);
}

TEST(LightEstimate, TwoLightsCloseTogetherGiveFiniteSensibleLights) {
  const Eigen::Vector3d a(2.0, -3.0, 4.0), b(2.2, -3.0, 4.0);
  const Scene s = MakeScene({a, b}, 2.0, 1.0);
  const LightEstimate e = Estimate(s);
  ASSERT_GE(e.lights.size(), 1u);
  ASSERT_LE(e.lights.size(), 2u);
  for (const auto& l : e.lights) {
    ASSERT_TRUE(l.position_m.allFinite());
    // Within 5% of one of them (0.2 m apart at 5 m: the rays cannot tell them apart; measured
    // one light, 2.6% from one and 2.2% from the other).
    EXPECT_LT(std::min(RelativeError(l, a, s), RelativeError(l, b, s)), 0.05);
  }
}

TEST(LightEstimate, NoHighlightsNoLight) {
  Scene s = MakeScene({}, 0.0, 0.0);
  EXPECT_TRUE(Estimate(s).lights.empty());
}

TEST(LightEstimate, ASingleHighlightIsNoLight) {
  Scene s = MakeScene({Eigen::Vector3d(2.0, -3.0, 4.0)}, 0.0, 0.0);
  bool kept = false;
  for (auto& l : s.lobes) {
    if (!l.empty() && !kept) {
      kept = true;
    } else {
      l.clear();
    }
  }
  const LightEstimate e = Estimate(s);
  EXPECT_TRUE(e.lights.empty());
  EXPECT_EQ(e.ray_light.size(), 1u);
}

TEST(LightEstimate, ThirtyPercentOutliersDoNotMoveTheLight) {
  const Eigen::Vector3d light(2.0, -3.0, 4.0);
  Scene s = MakeScene({light}, 2.0, 1.0);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (size_t i = 0; i < s.lobes.size(); ++i) {
    for (auto& lobe : s.lobes[i]) {
      if (u(rng) < 0.3) {  // a spurious peak anywhere on the normal's side
        Eigen::Vector3d d(g(rng), g(rng), g(rng));
        d.normalize();
        if (d.dot(s.normal[i].cast<double>()) < 0) d = -d;
        lobe.centre_dir = d.cast<float>();
      }
    }
  }
  const LightEstimate e = Estimate(s);
  ASSERT_GE(e.lights.size(), 1u);
  // Measured: 1.8%.
  EXPECT_LT(RelativeError(e.lights[0], light, s), 0.04);
}

TEST(LightEstimate, GrazingPeaksAreNotReflected) {
  std::vector<Eigen::Vector3f> p = {Eigen::Vector3f::Zero()}, n = {Eigen::Vector3f::UnitZ()};
  PhongLobe grazing;
  grazing.centre_dir = Eigen::Vector3f(1.0f, 0.0f, 0.01f).normalized();
  PhongLobe fine;  // sharp, so that the off-specular correction (0.5 tan(theta) / n) is 4e-5 rad
  fine.centre_dir = Eigen::Vector3f(0.5f, 0.0f, 0.8f).normalized();
  fine.exponent = 1e4f;
  std::vector<std::vector<PhongLobe>> lobes = {{grazing, fine}};
  const auto rays = RaysFromLobes(p, n, lobes);
  ASSERT_EQ(rays.size(), 1u);
  EXPECT_NEAR(rays[0].dir.dot(Eigen::Vector3d(-0.5, 0.0, 0.8).normalized()), 1.0, 1e-8);
  // A broad lobe's peak is tilted back towards the normal before reflection, and reflection
  // keeps the polar angle: the ray leans towards the normal by 0.5 tan(32 deg) / 10 = 0.031 rad.
  fine.exponent = 10.0f;
  lobes = {{fine}};
  const auto broad = RaysFromLobes(p, n, lobes);
  const double tilt = std::acos(broad[0].dir.z()) - std::acos(0.8 / std::sqrt(0.89));
  EXPECT_NEAR(-tilt, 0.5 * std::tan(std::acos(0.8 / std::sqrt(0.89))) / 10.0, 1e-6);
}

// Ceres' numeric check of the automatic derivatives (Ridders' method, as the Phong costs use).
template <typename Cost, typename Functor>
void ExpectGradientsMatch(Functor* functor, std::vector<double> x, const ceres::Manifold* m) {
  Cost cost(functor);
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  std::vector<const ceres::Manifold*> manifolds = {m};
  ceres::GradientChecker checker(&cost, m ? &manifolds : nullptr, nd);
  ceres::GradientChecker::ProbeResults results;
  double* params[] = {x.data()};
  EXPECT_TRUE(checker.Probe(params, 1e-7, &results)) << results.error_log;
}

TEST(LightCost, HandComputedResiduals) {
  const PointLightRayCost c(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  double x[3] = {0.0, 3.0, 4.0}, r[3];
  c(x, r);  // unit direction (0, 0.6, 0.8) minus (0, 0, 1)
  EXPECT_DOUBLE_EQ(r[0], 0.0);
  EXPECT_DOUBLE_EQ(r[1], 0.6);
  EXPECT_NEAR(r[2], -0.2, 1e-15);
  double behind[3] = {0.0, 0.0, -2.0};
  c(behind, r);  // 180 degrees: the chord is 2, its largest value
  EXPECT_DOUBLE_EQ(std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), 2.0);
  double on_origin[3] = {0.0, 0.0, 0.0};
  c(on_origin, r);
  EXPECT_TRUE(std::isfinite(r[2]));
}

TEST(LightCost, GradientChecks) {
  const Eigen::Vector3d o(0.3, -0.2, 0.1), d = Eigen::Vector3d(0.2, 0.1, 1.0).normalized();
  using PointCost = ceres::AutoDiffCostFunction<PointLightRayCost, 3, 3>;
  // Near, at a right angle (grazing to the ray), far away, and behind the ray.
  for (const std::vector<double>& x :
       {std::vector<double>{1.0, 2.0, 3.0}, std::vector<double>{5.0, 0.0, 0.1},
        std::vector<double>{300.0, -200.0, 1e4}, std::vector<double>{0.1, 0.0, -3.0}}) {
    ExpectGradientsMatch<PointCost>(new PointLightRayCost(o, d), x, nullptr);
  }
  using DirCost = ceres::AutoDiffCostFunction<DirectionalLightRayCost, 3, 3>;
  ceres::SphereManifold<3> sphere;
  ExpectGradientsMatch<DirCost>(new DirectionalLightRayCost(d), {0.0, 0.6, 0.8}, &sphere);
}

}  // namespace
}  // namespace lumitree
