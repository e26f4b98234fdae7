#include "scene/light_refine.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace lumitree {
namespace {

// The size starts here, not at 0: on the flat top (theta <= beta) every derivative is 0, and at
// beta = 0 exactly the lobe is the point light's, which has no derivative in the size.
constexpr double kStartAngularRadiusRad = 0.01;

}  // namespace

LightRefineResult RefineLight(const LightField& lf, const MaterialFitInput& in, size_t light,
                              std::span<const RefineMaterial> materials,
                              const Eigen::AlignedBox3d& scene, const LightRefineOptions& o) {
  LightRefineResult out;
  out.light = in.lights[light];
  for (const RefineMaterial& m : materials) out.materials.push_back(m.material);
  const SceneLight& start = in.lights[light];
  const bool point = start.type == LightType::kPoint;
  const double distance_m = point ? (start.position_m.cast<double>() - scene.center()).norm() : 0.0;
  double x[3], size[1];
  for (int c = 0; c < 3; ++c) x[c] = point ? start.position_m[c] : start.direction[c];
  if (point) {
    size[0] =
        start.radius_m > 0.0f ? start.radius_m : std::sin(kStartAngularRadiusRad) * distance_m;
  } else {
    size[0] = start.angular_radius_rad > 0.0f ? start.angular_radius_rad : kStartAngularRadiusRad;
  }
  // Per material: log n, then the colour.
  std::vector<std::array<double, 4>> lobe(materials.size());
  ceres::Problem problem;
  for (size_t m = 0; m < materials.size(); ++m) {
    const SceneMaterial& mat = materials[m].material;
    lobe[m] = {std::log(std::max(1.0f, mat.exponent)), mat.specular_rgb[0], mat.specular_rgb[1],
               mat.specular_rgb[2]};
    std::vector<size_t> lit;
    for (size_t i : materials[m].leaves) {
      if (in.visible_lights[i] & (1u << light)) lit.push_back(i);
    }
    const std::vector<MaterialSample> picks = PickMaterialSamples(lf, in, lit, o.max_samples);
    for (const MaterialSample& p : picks) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<LightSampleCost, 3, 3, 1, 1, 3>(new LightSampleCost(
              mat.shape, start.type, in.position_m[p.leaf].cast<double>(),
              in.normal[p.leaf].cast<double>(), LitDirections(in, p.leaf, static_cast<int>(light)),
              p.sample->dir_to_camera.cast<double>(), in.background_rgb[p.leaf].cast<double>(),
              p.sample->rgb.cast<double>())),
          new ceres::HuberLoss(kSpecularHuberScale), x, size, &lobe[m][0], &lobe[m][1]);
    }
    out.samples += picks.size();
    if (!picks.empty()) BoundSpecularLobe(&problem, &lobe[m][0], &lobe[m][1]);
  }
  if (out.samples == 0) return out;
  if (point) {
    const double reach = o.max_move_share * distance_m;
    for (int c = 0; c < 3; ++c) {
      problem.SetParameterLowerBound(x, c, x[c] - reach);
      problem.SetParameterUpperBound(x, c, x[c] + reach);
    }
    problem.SetParameterUpperBound(size, 0, reach);
  } else {
    problem.SetManifold(x, new ceres::SphereManifold<3>());
    problem.SetParameterUpperBound(size, 0, 0.5);  // 29 deg: larger is no longer a light's disc
  }
  problem.SetParameterLowerBound(size, 0, 0.0);
  ceres::Solver::Options so;
  so.max_num_iterations = o.max_iterations;
  so.linear_solver_type = ceres::DENSE_QR;
  so.num_threads = std::max(1, o.threads);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.cost_before = summary.initial_cost;
  out.cost_after = summary.final_cost;
  bool finite = std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]) &&
                std::isfinite(size[0]) && std::isfinite(summary.final_cost);
  for (const auto& l : lobe) {
    for (double v : l) finite = finite && std::isfinite(v);
  }
  if (!finite || !summary.IsSolutionUsable() || !(summary.final_cost < summary.initial_cost))
    return out;
  out.refined = true;
  if (point) {
    out.light.position_m = Eigen::Vector3f(x[0], x[1], x[2]);
    out.light.radius_m = static_cast<float>(size[0]);
  } else {
    out.light.direction = Eigen::Vector3d(x[0], x[1], x[2]).normalized().cast<float>();
    out.light.angular_radius_rad = static_cast<float>(size[0]);
  }
  for (size_t m = 0; m < materials.size(); ++m) {
    out.materials[m].exponent = static_cast<float>(std::exp(lobe[m][0]));
    out.materials[m].specular_rgb = Eigen::Vector3f(lobe[m][1], lobe[m][2], lobe[m][3]);
  }
  return out;
}

}  // namespace lumitree
