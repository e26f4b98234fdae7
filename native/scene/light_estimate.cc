#include "scene/light_estimate.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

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

// Rays within `sigmas` of their own expected error of the light.
std::vector<size_t> Inliers(std::span<const LightRay> rays, const std::vector<bool>& taken,
                            const EstimatedLight& light, double sigmas) {
  std::vector<size_t> in;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!taken[i] && AngleTo(rays[i], light) < sigmas * rays[i].sigma_rad) in.push_back(i);
  }
  return in;
}

// The evidence a set of rays gives: a precise ray (sigma at most kPreciseSigma) counts 1, a vague
// one (sigma / kPreciseSigma)^-2, as its information does: a handful of vague peaks on a shadow
// edge cannot outvote three sharp highlights.
constexpr double kPreciseSigma = 2.0 * kDegToRad;
double RayWeight(const LightRay& ray) {
  return std::min(1.0, std::pow(kPreciseSigma / ray.sigma_rad, 2));
}

// The support of a hypothesis: the summed weight of its inliers (those Inliers() lists), without
// building the list (the search scores thousands of hypotheses a round).
double SupportOf(std::span<const LightRay> rays, const std::vector<bool>& taken,
                 const EstimatedLight& light, double sigmas) {
  double s = 0.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!taken[i] && AngleTo(rays[i], light) < sigmas * rays[i].sigma_rad) {
      s += RayWeight(rays[i]);
    }
  }
  return s;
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

void Refine(std::span<const LightRay> rays, const std::vector<size_t>& inliers, double loss_sigmas,
            const SolverOptions& solver, EstimatedLight* light) {
  ceres::Problem problem;
  double x[3];
  const bool point = light->type == LightType::kPoint;
  const Eigen::Vector3d& start = point ? light->position_m : light->direction;
  for (int k = 0; k < 3; ++k) x[k] = start[k];
  for (size_t i : inliers) {
    const double weight = 1.0 / rays[i].sigma_rad;
    ceres::CostFunction* cost =
        point ? PointLightRayCost::Create(rays[i].origin_m, rays[i].dir, weight)
              : DirectionalLightRayCost::Create(rays[i].dir, weight);
    // Residuals in units of the ray's sigma (the chord is the angle, for small angles).
    problem.AddResidualBlock(cost, new ceres::CauchyLoss(loss_sigmas), x);
  }
  if (!point) problem.SetManifold(x, new ceres::SphereManifold<3>());
  ceres::Solver::Summary summary;
  ceres::Solve(solver.ToCeres(), &problem, &summary);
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

namespace {

// The scene's centre and radius, for telling a far point light from a directional one.
struct SceneExtent {
  Eigen::Vector3d centre;
  double radius = 1.0;
};

// RANSAC over the free rays: the best-supported hypothesis from ray pairs (every pair when there
// are few, as sharp highlights give a handful of rays; else a sample), with now and then a
// directional hypothesis from one ray. Nothing when too few rays are free.
std::optional<std::pair<EstimatedLight, double>> BestHypothesis(std::span<const LightRay> rays,
                                                                const std::vector<bool>& taken,
                                                                double max_angle,
                                                                const LightEstimateOptions& o,
                                                                std::mt19937* rng) {
  std::vector<size_t> free;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!taken[i]) free.push_back(i);
  }
  if (free.size() < o.min_rays) return std::nullopt;
  std::uniform_int_distribution<size_t> pick(0, free.size() - 1);
  std::optional<EstimatedLight> best;
  double best_support = 0.0;
  auto consider = [&](const EstimatedLight& h) {
    const double support = SupportOf(rays, taken, h, max_angle);
    if (support > best_support) best_support = support, best = h;
  };
  const size_t pairs = free.size() * (free.size() - 1) / 2;
  const bool all_pairs = pairs <= static_cast<size_t>(o.hypotheses);
  const size_t tries = all_pairs ? pairs : static_cast<size_t>(o.hypotheses);
  size_t pa = 0, pb = 1;
  for (size_t t = 0; t < tries; ++t) {
    const LightRay& a = rays[free[all_pairs ? pa : pick(*rng)]];
    const LightRay& b = rays[free[all_pairs ? pb : pick(*rng)]];
    if (all_pairs && ++pb == free.size()) pb = ++pa + 1;
    if (auto h = FromPair(a, b)) consider(*h);
    if (t % 8 == 0) {
      EstimatedLight d;
      d.type = LightType::kDirectional;
      d.direction = a.dir;
      consider(d);
    }
  }
  if (!best) return std::nullopt;
  return std::pair{*best, best_support};
}

// The highlights of one convex object fix a light's direction but hardly its distance: their rays
// are nearly parallel, and a directional light may fit them as well as the point light that cast
// them. A point started kPointStartRadii scene radii out along the direction and refined on the
// same rays takes the directional light's place where it holds at least the same support within
// directional_distance. Only a point light can then be moved along its direction by the later
// refinements, on the samples (scene/light_refine.h) and on the diffuse shading
// (scene/shading_light_fit.h); a sun's rays come from surfaces spread across the scene and do not
// meet at any near point.
constexpr double kPointStartRadii = 2.0;

void PreferPoint(std::span<const LightRay> rays, const std::vector<bool>& taken, double max_angle,
                 const SceneExtent& scene, const LightEstimateOptions& o,
                 EstimatedLight* directional) {
  EstimatedLight point = *directional;
  point.type = LightType::kPoint;
  point.position_m = scene.centre + kPointStartRadii * scene.radius * directional->direction;
  Refine(rays, Inliers(rays, taken, *directional, 2.0 * max_angle), o.inlier_sigmas, o.solver,
         &point);
  if ((point.position_m - scene.centre).norm() > o.directional_distance * scene.radius) return;
  if (SupportOf(rays, taken, point, max_angle) >= SupportOf(rays, taken, *directional, max_angle))
    *directional = point;
}

// Refines on a generous inlier set (turning a point light beyond directional_distance scene
// radii into a directional one), then again on the final inliers, which it returns; a directional
// light then gives way to a point light that its rays support as well (PreferPoint).
std::vector<size_t> RefineHypothesis(std::span<const LightRay> rays, const std::vector<bool>& taken,
                                     double max_angle, const SceneExtent& scene,
                                     const LightEstimateOptions& o, EstimatedLight* light) {
  const double loss_sigmas = o.inlier_sigmas;
  Refine(rays, Inliers(rays, taken, *light, 2.0 * max_angle), loss_sigmas, o.solver, light);
  if (light->type == LightType::kPoint &&
      (light->position_m - scene.centre).norm() > o.directional_distance * scene.radius) {
    light->type = LightType::kDirectional;
    light->direction = (light->position_m - scene.centre).normalized();
    Refine(rays, Inliers(rays, taken, *light, 2.0 * max_angle), loss_sigmas, o.solver, light);
  }
  Refine(rays, Inliers(rays, taken, *light, max_angle), loss_sigmas, o.solver, light);
  if (light->type == LightType::kDirectional) PreferPoint(rays, taken, max_angle, scene, o, light);
  return Inliers(rays, taken, *light, max_angle);
}

// Takes the light's rays, and its noisy tail (rays within kTailFactor times the inlier angle):
// left free, those rays would line up into spurious lights next to this one.
void TakeRays(std::span<const LightRay> rays, const std::vector<size_t>& in, double max_angle,
              EstimatedLight light, std::vector<bool>* taken, LightEstimate* out) {
  std::vector<double> angles;
  for (size_t i : in) angles.push_back(AngleTo(rays[i], light) / kDegToRad);
  for (size_t i : Inliers(rays, *taken, light, kTailFactor * max_angle)) {
    (*taken)[i] = true;
    out->ray_light[i] = static_cast<int>(out->lights.size());
  }
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  light.median_angle_deg = angles[angles.size() / 2];
  light.rays = in.size();
  out->lights.push_back(light);
}

}  // namespace

LightEstimate EstimateLights(std::span<const LightRay> rays, const Eigen::AlignedBox3d& scene,
                             const LightEstimateOptions& o) {
  LightEstimate out;
  out.ray_light.assign(rays.size(), -1);
  std::vector<bool> taken(rays.size(), false);
  const double max_angle = o.inlier_sigmas;  // in sigmas of each ray
  SceneExtent extent;
  extent.centre =
      scene.isEmpty() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(scene.center());
  extent.radius = scene.isEmpty() ? 1.0 : std::max(0.5 * scene.diagonal().norm(), 1e-6);
  std::mt19937 rng(o.seed);
  double first_support = 0.0;
  for (int round = 0; round < o.max_lights; ++round) {
    const auto best = BestHypothesis(rays, taken, max_angle, o, &rng);
    if (!best || best->second < static_cast<double>(o.min_rays)) break;
    EstimatedLight light = best->first;
    const std::vector<size_t> in = RefineHypothesis(rays, taken, max_angle, extent, o, &light);
    const double support = SupportOf(rays, taken, light, max_angle);
    const double needed = out.lights.empty()
                              ? static_cast<double>(o.min_rays)
                              : std::max<double>(o.min_rays, o.min_share_of_first * first_support);
    if (support < needed) break;
    if (out.lights.empty()) first_support = support;
    if (light.type == LightType::kPoint && !scene.isEmpty() && scene.contains(light.position_m))
      break;
    TakeRays(rays, in, max_angle, light, &taken, &out);
  }
  return out;
}

}  // namespace lumitree
