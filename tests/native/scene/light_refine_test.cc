#include "scene/light_refine.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>

#include "scene/specular_cost.h"

namespace lumitree {
namespace {

TEST(LightSampleCost, HandComputedResidual) {
  // Leaf at the origin, normal +Z; a light of radius 0.5 m at (3, 0, 4) (5 m: beta = 5.74 deg);
  // the viewer 3 deg off the mirror direction (-0.6, 0, 0.8) is on the disc: the full colour.
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  const double base = std::atan2(0.8, -0.6), t = base + 3.0 * M_PI / 180;
  const Eigen::Vector3d v(std::cos(t), 0.0, std::sin(t)), bg(0.1, 0.1, 0.1), obs(0.6, 0.4, 0.3);
  const LightSampleCost c(LobeShape::kPhong, LightType::kPoint, Eigen::Vector3d::Zero(), n, {}, v,
                          bg, obs);
  double light[3] = {3, 0, 4}, size = 0.5, log_n = std::log(1e4), ks[3] = {0.5, 0.3, 0.1}, r[3];
  ASSERT_TRUE(c(light, &size, &log_n, ks, r));
  EXPECT_NEAR(r[0], 0.0, 1e-12);  // log(1.6) - log(1 + 0.1 + 0.5)
  EXPECT_NEAR(r[2], std::log(1.3) - std::log(1.2), 1e-12);
  // A point light (size 0) at n = 1e4: 3 deg off is far outside its lobe, the background only.
  size = 0.0;
  ASSERT_TRUE(c(light, &size, &log_n, ks, r));
  const double bell = std::pow(std::cos(3.0 * M_PI / 180), 1e4);  // 1.1e-6
  EXPECT_NEAR(r[0], std::log(1.6) - std::log(1.1 + 0.5 * bell), 1e-12);
  // The same light as a directional one of the same angular radius.
  const LightSampleCost d(LobeShape::kPhong, LightType::kDirectional, Eigen::Vector3d::Zero(), n,
                          {}, v, bg, obs);
  double dir[3] = {0.6, 0, 0.8}, beta = std::asin(0.1);
  ASSERT_TRUE(d(dir, &beta, &log_n, ks, r));
  EXPECT_NEAR(r[0], 0.0, 1e-12);
}

// Gradient checks, as for the other costs (Ridders' step 1e-4 relative, 1e-6 precision): on the
// bell outside the disc, near its edge, grazing, with a fixed second light, for every shape and
// light type (an area light 25 deg off its axis), and exponents up to 1e4. Inside the disc the
// lobe is flat (all derivatives of the light are 0, which the checker also confirms).
TEST(LightSampleCost, GradientChecks) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, 0.2, 1.0).normalized(), p(0.1, -0.2, 0.3);
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  const std::vector<LitDirection> other = {{Eigen::Vector3d(-0.5, 0.2, 0.84).normalized(), 0.02}};
  int checked = 0;
  for (LobeShape shape :
       {LobeShape::kPhong, LobeShape::kBlinnPhong, LobeShape::kGgx, LobeShape::kMicrofacet}) {
    for (LightType type : {LightType::kPoint, LightType::kDirectional, LightType::kArea}) {
      double light[3] = {2.0, -3.0, 4.0};
      // An area light facing 25 deg off the way to p: its emitter weight 0.91 there.
      SceneLight scene_light;
      scene_light.type = type;
      const Eigen::Vector3d to_p = (p - Eigen::Vector3d(2, -3, 4)).normalized();
      scene_light.direction =
          (Eigen::AngleAxisd(25.0 * M_PI / 180.0, to_p.unitOrthogonal()) * to_p).cast<float>();
      const Eigen::Vector3d l = type != LightType::kDirectional
                                    ? (Eigen::Vector3d(2, -3, 4) - p).normalized()
                                    : Eigen::Vector3d(2, -3, 4).normalized();
      if (type == LightType::kDirectional) {
        for (int c = 0; c < 3; ++c) light[c] = l[c];
      }
      const Eigen::Vector3d mirror = 2.0 * n.dot(l) * n - l;
      const Eigen::Vector3d side = mirror.cross(n).normalized();
      for (double off_rad : {0.03, 0.08, 0.3}) {
        for (double exponent : {50.0, 1e3, 1e4}) {
          const Eigen::Vector3d v =
              (std::cos(off_rad) * mirror + std::sin(off_rad) * side).normalized();
          // Where the lobe is below 1e-6 its derivatives are ~1e-10 and Ridders' differences
          // carry an absolute error of ~1e-15 (measured), a relative 1e-5: nothing to check.
          const double beta = type != LightType::kDirectional
                                  ? std::asin(0.1 / (Eigen::Vector3d(2, -3, 4) - p).norm())
                                  : 0.02;
          if (SpecularFalloff(shape, n.data(), l.data(), v.data(), exponent, beta) < 1e-6) continue;
          for (const auto& others : {std::vector<LitDirection>{}, other}) {
            const std::unique_ptr<ceres::CostFunction> cost(LightSampleCost::Create(
                shape, scene_light, p, n, others, v, Eigen::Vector3d(0.1, 0.1, 0.1),
                Eigen::Vector3d(0.4, 0.3, 0.2)));
            const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
            ceres::GradientChecker checker(cost.get(), no_manifolds, nd);
            double size = type != LightType::kDirectional ? 0.1 : 0.02;  // beta 1.1 deg
            double log_n = std::log(exponent), ks[3] = {0.5, 0.4, 0.3};
            double* params[] = {light, &size, &log_n, ks};
            ceres::GradientChecker::ProbeResults results;
            EXPECT_TRUE(checker.Probe(params, 1e-6, &results))
                << "shape " << int(shape) << " type " << int(type) << " off " << off_rad << " n "
                << exponent << ": " << results.error_log;
            ++checked;
          }
        }
      }
    }
  }
  // Grazing: the light 3 deg above the surface's horizon, the viewer near its mirror direction.
  {
    const Eigen::Vector3d nz = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d l(std::cos(3.0 * M_PI / 180), 0.0, std::sin(3.0 * M_PI / 180));
    double light[3];
    for (int c = 0; c < 3; ++c) light[c] = 5.0 * l[c];
    const Eigen::Vector3d v =
        Eigen::Vector3d(-std::cos(4.0 * M_PI / 180), 0.01, std::sin(4.0 * M_PI / 180)).normalized();
    for (LobeShape shape :
         {LobeShape::kPhong, LobeShape::kBlinnPhong, LobeShape::kGgx, LobeShape::kMicrofacet}) {
      const std::unique_ptr<ceres::CostFunction> cost(
          LightSampleCost::Create(shape, SceneLight{}, Eigen::Vector3d::Zero(), nz, {}, v,
                                  Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(0.4, 0.3, 0.2)));
      const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
      ceres::GradientChecker checker(cost.get(), no_manifolds, nd);
      double size = 0.05, log_n = std::log(200.0), ks[3] = {0.5, 0.4, 0.3};
      double* params[] = {light, &size, &log_n, ks};
      ceres::GradientChecker::ProbeResults results;
      EXPECT_TRUE(checker.Probe(params, 1e-6, &results))
          << "grazing, shape " << int(shape) << ": " << results.error_log;
      double r[3];
      ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
      EXPECT_TRUE(std::isfinite(r[0]) && std::isfinite(r[1]) && std::isfinite(r[2]));
      ++checked;
    }
  }
  EXPECT_GT(checked, 20);
  std::printf("%d LightSampleCost cases checked\n", checked);
}

// The fixed-lights cost with a sized light: the material fit's derivatives in n and colour; for
// every shape, also with the light an area light seen 60 degrees off its normal (the emitter's
// weight between cos 60 and 1 depends on n too).
TEST(SpecularCost, GradientChecksWithASizedLight) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, 0.2, 1.0).normalized();
  const Eigen::Vector3d l = Eigen::Vector3d(0.6, 0.1, 0.8).normalized();
  const Eigen::Vector3d mirror = 2.0 * n.dot(l) * n - l, side = mirror.cross(n).normalized();
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  for (LobeShape shape :
       {LobeShape::kPhong, LobeShape::kBlinnPhong, LobeShape::kGgx, LobeShape::kMicrofacet}) {
    for (double emission_cosine : {1.0, 0.5}) {
      for (double off_rad : {0.06, 0.1, 0.2}) {  // 0.4 rad: the lobe is 1e-8 (see above)
        const Eigen::Vector3d v =
            (std::cos(off_rad) * mirror + std::sin(off_rad) * side).normalized();
        const std::unique_ptr<ceres::CostFunction> cost(SpecularSampleCost::Create(
            shape, n, {{l, 0.05, emission_cosine}}, v, Eigen::Vector3d(0.1, 0.1, 0.1),
            Eigen::Vector3d(0.4, 0.3, 0.2)));
        const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
        ceres::GradientChecker checker(cost.get(), no_manifolds, nd);
        double log_n = std::log(300.0), ks[3] = {0.5, 0.4, 0.3};
        double* params[] = {&log_n, ks};
        ceres::GradientChecker::ProbeResults results;
        EXPECT_TRUE(checker.Probe(params, 1e-6, &results))
            << int(shape) << " " << emission_cosine << " " << off_rad << ": " << results.error_log;
      }
    }
  }
}

// A mirror-like sphere cap lit by a sphere light, every leaf's samples scattered about its
// mirror direction: the refinement finds the light and its size from a start 10% too far along
// the depth with no size (the light estimate's typical error on sharp highlights).
struct RefineScene {
  LightField lf;
  std::vector<Eigen::Vector3f> pos, normal, bg;
  std::vector<std::vector<PhongLobe>> lobes;
  std::vector<uint8_t> visible;
  std::vector<SceneLight> lights;
  std::vector<size_t> leaves;
  SceneLight truth;
  SceneMaterial material;

  // noise: on the radiance; normal_noise_rad: on the normals the fit is given (the leaf normals'
  // median error at 256 px is 0.5 deg, lightfield/leaf_normals.h).
  RefineScene(double noise, uint32_t seed, double normal_noise_rad = 0.0) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    truth.position_m = Eigen::Vector3f(2.0f, -3.0f, 4.0f);
    truth.radius_m = 0.3f;
    const double exponent = 3000.0;
    const Eigen::Vector3d ks(6.0, 6.0, 6.0), diffuse(0.05, 0.05, 0.06);
    const Eigen::Vector3d to_light = truth.position_m.cast<double>().normalized();
    lf.leaf_offset.push_back(0);
    for (int i = 0; i < 300; ++i) {
      // Normals within 20 deg of the half-way direction of light and ring (the highlight cap).
      const Eigen::Vector3d axis =
          (to_light + Eigen::Vector3d(1, 0, 0.5).normalized()).normalized();
      const Eigen::Vector3d nrm =
          (axis + 0.35 * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
      const Eigen::Vector3d p = 0.7 * nrm;
      const Eigen::Vector3d l = truth.DirectionFrom(p.cast<float>()).cast<double>();
      const double beta = truth.AngularRadiusFrom(p.cast<float>());
      const Eigen::Vector3d mirror = 2.0 * nrm.dot(l) * nrm - l;
      for (int view = 0; view < 40; ++view) {
        const Eigen::Vector3d v =
            (mirror + 0.08 * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
        const double f =
            SpecularFalloff(LobeShape::kPhong, nrm.data(), l.data(), v.data(), exponent, beta);
        lf.samples.emplace_back((diffuse + ks * f + noise * Eigen::Vector3d(g(rng), g(rng), g(rng)))
                                    .cwiseMax(0.0)
                                    .cast<float>(),
                                v.cast<float>(), view);
      }
      lf.leaf_offset.push_back(lf.samples.size());
      pos.push_back(p.cast<float>());
      normal.push_back(
          (nrm + normal_noise_rad / std::sqrt(2.0) * Eigen::Vector3d(g(rng), g(rng), g(rng)))
              .normalized()
              .cast<float>());
      bg.push_back(diffuse.cast<float>());
      leaves.push_back(i);
    }
    lobes.resize(pos.size());
    visible.assign(pos.size(), 1);
    SceneLight start = truth;
    start.position_m = 1.1f * truth.position_m;
    start.radius_m = 0.0f;
    lights = {start};
    material.exponent = 600.0f;  // what the point-light fit finds for such a disc
    material.specular_rgb = Eigen::Vector3f(8.0f, 8.0f, 8.0f);
  }
  MaterialFitInput Input() const { return {pos, normal, bg, visible, lobes, lights}; }
};

TEST(LightRefine, RecoversThePositionAndSizeOfASphereLight) {
  struct Case {
    double noise, normal_noise_rad;
  };
  for (const Case c : {Case{0.0, 0.0}, Case{0.02, 0.0}, Case{0.02, 0.01}}) {
    const double noise = c.noise;
    const RefineScene s(noise, 5, c.normal_noise_rad);
    Eigen::AlignedBox3d box(Eigen::Vector3d::Constant(-0.7), Eigen::Vector3d::Constant(0.7));
    const std::vector<RefineMaterial> m = {{s.leaves, s.material}};
    const LightRefineResult r = RefineLight(s.lf, s.Input(), 0, m, box, {});
    ASSERT_TRUE(r.refined) << noise;
    const double distance = s.truth.position_m.norm();
    const double error = (r.light.position_m - s.truth.position_m).norm() / distance;
    std::printf(
        "noise %.2f, normals %.3f rad: position error %.4f of the distance, radius %.4f m (truth "
        "0.3), n %.0f\n",
        noise, c.normal_noise_rad, error, r.light.radius_m, r.materials[0].exponent);
    // Measured (the thesis, §5): position error 0.0000, 0.0001 and 0.0097 of the distance; radius
    // 0.300, 0.300 and 0.296 m. The normals' error dominates, as on the rendered scene.
    EXPECT_LT(error, c.normal_noise_rad > 0 ? 0.025 : 0.001) << noise;
    EXPECT_NEAR(r.light.radius_m, 0.3, c.normal_noise_rad > 0 ? 0.03 : 0.002) << noise;
    EXPECT_TRUE(r.light.position_m.allFinite());
    EXPECT_LT(r.cost_after, r.cost_before);
  }
}

TEST(LightRefine, ADirectionalLightKeepsAUnitDirectionAndFindsItsAngularSize) {
  // The same cap under a sun-like light: direction (2, -3, 4) normalised, angular radius 0.05
  // rad; the start is 3 deg off with no size.
  RefineScene s(0.0, 7);
  SceneLight sun;
  sun.type = LightType::kDirectional;
  sun.direction = s.truth.position_m.normalized();
  sun.angular_radius_rad = 0.05f;
  // Re-render the samples under the sun.
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (size_t i = 0; i < s.pos.size(); ++i) {
    const Eigen::Vector3d n = s.normal[i].cast<double>(), l = sun.direction.cast<double>();
    const Eigen::Vector3d mirror = 2.0 * n.dot(l) * n - l;
    for (size_t j = s.lf.leaf_offset[i]; j < s.lf.leaf_offset[i + 1]; ++j) {
      const Eigen::Vector3d v =
          (mirror + 0.08 * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
      const double f =
          SpecularFalloff(LobeShape::kPhong, n.data(), l.data(), v.data(), 3000.0, 0.05);
      s.lf.samples[j] = LightFieldSample(
          (Eigen::Vector3d(0.05, 0.05, 0.06) + 6.0 * Eigen::Vector3d::Ones() * f).cast<float>(),
          v.cast<float>(), s.lf.samples[j].view());
    }
  }
  SceneLight start = sun;
  start.angular_radius_rad = 0.0f;
  const Eigen::Vector3f axis = sun.direction.unitOrthogonal();
  start.direction = Eigen::AngleAxisf(3.0f * static_cast<float>(M_PI) / 180, axis) * sun.direction;
  s.lights = {start};
  Eigen::AlignedBox3d box(Eigen::Vector3d::Constant(-0.7), Eigen::Vector3d::Constant(0.7));
  const std::vector<RefineMaterial> m = {{s.leaves, s.material}};
  const LightRefineResult r = RefineLight(s.lf, s.Input(), 0, m, box, {});
  ASSERT_TRUE(r.refined);
  EXPECT_EQ(r.light.type, LightType::kDirectional);
  EXPECT_NEAR(r.light.direction.norm(), 1.0f, 1e-6f);
  const double angle_deg =
      std::acos(std::min(1.0f, r.light.direction.dot(sun.direction))) * 180 / M_PI;
  std::printf("directional: %.4f deg off, angular radius %.4f rad (truth 0.05)\n", angle_deg,
              r.light.angular_radius_rad);
  // Measured: 0.0000 deg, 0.0500 rad (noise-free samples).
  EXPECT_LT(angle_deg, 0.05);
  EXPECT_NEAR(r.light.angular_radius_rad, 0.05, 0.002);
}

TEST(LightRefine, ASingleSampleGivesAFiniteLightWithinItsBounds) {
  // One sample and eight parameters (light 3, size 1, log n 1, colour 3): a rank-deficient
  // problem. Levenberg-Marquardt's damping keeps the step finite, and the bounds hold.
  RefineScene s(0.0, 5);
  s.lf.samples.resize(1);
  s.lf.leaf_offset.assign(s.pos.size() + 1, 1);
  s.lf.leaf_offset[0] = 0;
  Eigen::AlignedBox3d box(Eigen::Vector3d::Constant(-0.7), Eigen::Vector3d::Constant(0.7));
  const std::vector<RefineMaterial> m = {{s.leaves, s.material}};
  const LightRefineResult r = RefineLight(s.lf, s.Input(), 0, m, box, {});
  EXPECT_EQ(r.samples, 1u);
  EXPECT_TRUE(r.light.position_m.allFinite());
  EXPECT_TRUE(std::isfinite(r.light.radius_m) && r.light.radius_m >= 0.0f);
  const double distance = s.lights[0].position_m.norm();
  EXPECT_LE((r.light.position_m - s.lights[0].position_m).lpNorm<Eigen::Infinity>(),
            0.5 * distance + 1e-4);
  ASSERT_EQ(r.materials.size(), 1u);
  EXPECT_TRUE(std::isfinite(r.materials[0].exponent) && r.materials[0].exponent >= 1.0f);
  EXPECT_TRUE(r.materials[0].specular_rgb.allFinite());
}

TEST(LightRefine, NoLitSampleLeavesTheLightAsItWas) {
  RefineScene s(0.0, 5);
  s.visible.assign(s.pos.size(), 0);  // all in shadow
  Eigen::AlignedBox3d box(Eigen::Vector3d::Constant(-0.7), Eigen::Vector3d::Constant(0.7));
  const std::vector<RefineMaterial> m = {{s.leaves, s.material}};
  const LightRefineResult r = RefineLight(s.lf, s.Input(), 0, m, box, {});
  EXPECT_FALSE(r.refined);
  EXPECT_EQ(r.light.position_m, s.lights[0].position_m);
  EXPECT_EQ(r.light.radius_m, 0.0f);
}

}  // namespace
}  // namespace lumitree
