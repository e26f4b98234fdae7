#include "scene/light_estimate.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include <ceres/ceres.h>

#include "scene/light_cost.h"

namespace lumitree {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kTailFactor = 3.0;

// The angle between a ray and a light, in radians.
double AngleTo(const LightRay& ray, const EstimatedLight& light) {
  const Eigen::Vector3d u = light.DirectionFrom(ray.origin_m);
  return std::acos(std::clamp(u.dot(ray.dir), -1.0, 1.0));
}

std::vector<size_t> Inliers(std::span<const LightRay> rays, const std::vector<bool>& taken,
                            const EstimatedLight& light, double max_angle) {
  std::vector<size_t> in;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!taken[i] && AngleTo(rays[i], light) < max_angle) in.push_back(i);
  }
  return in;
}

// Where two rays pass closest, if in front of both; else a directional guess when parallel.
std::optional<EstimatedLight> FromPair(const LightRay& a, const LightRay& b) {
  const Eigen::Vector3d w = a.origin_m - b.origin_m;
  const double c = a.dir.dot(b.dir), d = a.dir.dot(w), e = b.dir.dot(w);
  const double denom = 1.0 - c * c;
  EstimatedLight h;
  if (denom < 1e-8) {
    h.type = LightType::kDirectional;
    h.direction = (a.dir + b.dir).normalized();
    return h.direction.allFinite() ? std::optional(h) : std::nullopt;
  }
  const double ta = (c * e - d) / denom, tb = (e - c * d) / denom;
  if (!(ta > 0.0) || !(tb > 0.0)) return std::nullopt;
  h.position_m = 0.5 * (a.origin_m + ta * a.dir + b.origin_m + tb * b.dir);
  return h.position_m.allFinite() ? std::optional(h) : std::nullopt;
}

void Refine(std::span<const LightRay> rays, const std::vector<size_t>& inliers, double loss_chord,
            EstimatedLight* light) {
  ceres::Problem problem;
  double x[3];
  const bool point = light->type == LightType::kPoint;
  const Eigen::Vector3d& start = point ? light->position_m : light->direction;
  for (int k = 0; k < 3; ++k) x[k] = start[k];
  for (size_t i : inliers) {
    ceres::CostFunction* cost =
        point ? static_cast<ceres::CostFunction*>(
                    new ceres::AutoDiffCostFunction<PointLightRayCost, 3, 3>(
                        new PointLightRayCost(rays[i].origin_m, rays[i].dir)))
              : new ceres::AutoDiffCostFunction<DirectionalLightRayCost, 3, 3>(
                    new DirectionalLightRayCost(rays[i].dir));
    problem.AddResidualBlock(cost, new ceres::CauchyLoss(loss_chord), x);
  }
  if (!point) problem.SetManifold(x, new ceres::SphereManifold<3>());
  ceres::Solver::Options o;
  o.max_num_iterations = 50;
  o.linear_solver_type = ceres::DENSE_QR;
  o.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  const Eigen::Vector3d result(x[0], x[1], x[2]);
  if (!result.allFinite() || !summary.IsSolutionUsable()) return;  // keep the hypothesis
  if (point) {
    light->position_m = result;
  } else {
    light->direction = result.normalized();
  }
}

}  // namespace

Eigen::Vector3d EstimatedLight::DirectionFrom(const Eigen::Vector3d& point_m) const {
  if (type == LightType::kDirectional) return direction;
  const Eigen::Vector3d d = position_m - point_m;
  const double n = d.norm();
  return n > 0.0 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitZ();
}

LightEstimate EstimateLights(std::span<const LightRay> rays, const Eigen::AlignedBox3d& scene,
                             const LightEstimateOptions& o) {
  LightEstimate out;
  out.ray_light.assign(rays.size(), -1);
  std::vector<bool> taken(rays.size(), false);
  const double max_angle = o.inlier_angle_deg * kDegToRad;
  const double loss_chord = 2.0 * std::sin(0.5 * max_angle);
  const Eigen::Vector3d centre =
      scene.isEmpty() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(scene.center());
  const double radius = scene.isEmpty() ? 1.0 : std::max(0.5 * scene.diagonal().norm(), 1e-6);
  std::mt19937 rng(o.seed);
  for (int round = 0; round < o.max_lights; ++round) {
    std::vector<size_t> free;
    for (size_t i = 0; i < rays.size(); ++i) {
      if (!taken[i]) free.push_back(i);
    }
    if (free.size() < o.min_rays) break;
    std::uniform_int_distribution<size_t> pick(0, free.size() - 1);
    std::optional<EstimatedLight> best;
    size_t best_count = 0;
    auto consider = [&](const EstimatedLight& h) {
      const size_t n = Inliers(rays, taken, h, max_angle).size();
      if (n > best_count) best_count = n, best = h;
    };
    for (int t = 0; t < o.hypotheses; ++t) {
      const LightRay& a = rays[free[pick(rng)]];
      const LightRay& b = rays[free[pick(rng)]];
      if (auto h = FromPair(a, b)) consider(*h);
      if (t % 8 == 0) {  // now and then a directional hypothesis from one ray
        EstimatedLight d;
        d.type = LightType::kDirectional;
        d.direction = a.dir;
        consider(d);
      }
    }
    if (!best || best_count < o.min_rays) break;
    EstimatedLight light = *best;
    // Refine on a generous inlier set, then again on the final one.
    Refine(rays, Inliers(rays, taken, light, 2.0 * max_angle), loss_chord, &light);
    if (light.type == LightType::kPoint &&
        (light.position_m - centre).norm() > o.directional_distance * radius) {
      light.type = LightType::kDirectional;
      light.direction = (light.position_m - centre).normalized();
      Refine(rays, Inliers(rays, taken, light, 2.0 * max_angle), loss_chord, &light);
    }
    std::vector<size_t> in = Inliers(rays, taken, light, max_angle);
    Refine(rays, in, loss_chord, &light);
    in = Inliers(rays, taken, light, max_angle);
    if (in.size() < o.min_rays) break;
    std::vector<double> angles;
    for (size_t i : in) angles.push_back(AngleTo(rays[i], light) / kDegToRad);
    // The light's noisy tail (rays within kTailFactor times the inlier angle) is its own too:
    // left free, those rays would line up into spurious lights next to this one.
    for (size_t i : Inliers(rays, taken, light, kTailFactor * max_angle)) {
      taken[i] = true;
      out.ray_light[i] = static_cast<int>(out.lights.size());
    }
    std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
    light.median_angle_deg = angles[angles.size() / 2];
    light.rays = in.size();
    out.lights.push_back(light);
  }
  return out;
}

}  // namespace lumitree
