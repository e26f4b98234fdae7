#include "scene/area_light_try.h"

#include <algorithm>
#include <limits>
#include <utility>
#include <vector>

#include "geometry/fibonacci_sphere.h"
#include "scene/shading_light_search.h"

namespace lumitree {
namespace {

struct Screened {
  SceneLight area;
  double point_cost = 0.0, area_cost = std::numeric_limits<double>::infinity();
};

// Light k as an area light, where the highlights put it and where the point fit moved it (which
// made up for the emitter's cosine it lacks, by up to a third of its distance): the cheapest
// normal over the grid's directions that face the leaves' centre, against the point light, on a
// stride of the leaves.
Screened Screen(const ShadingFitInput& in, std::span<const size_t> leaves,
                std::vector<SceneLight> lights, size_t k, const Eigen::Vector3d& centre,
                const ShadingFitOptions& o, const AreaLightTryOptions& s) {
  const std::vector<size_t> stride = LeafStride(leaves, s.screen_leaves);
  Screened out;
  out.point_cost = LinearShadingCost(in, lights, stride, o.huber_scale);
  lights[k].type = LightType::kArea;
  for (const Eigen::Vector3f& at : {in.lights[k].position_m, lights[k].position_m}) {
    lights[k].position_m = at;
    const Eigen::Vector3d aim = centre - at.cast<double>();
    for (size_t i = 0; i < s.directions; ++i) {
      const Eigen::Vector3d m = FibonacciSphereDirection(i, s.directions);
      if (!(m.dot(aim) > 0.0)) continue;
      lights[k].direction = m.cast<float>();
      const double cost = LinearShadingCost(in, lights, stride, o.huber_scale);
      if (cost < out.area_cost) out.area_cost = cost, out.area = lights[k];
    }
  }
  return out;
}

}  // namespace

ShadingFitResult TryAreaLights(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadingFitOptions& o, ShadingFitResult fit,
                               const AreaLightTryOptions& screen) {
  fit.cost_as_points = fit.cost_after;
  if (!fit.fitted || leaves.empty()) return fit;
  const Eigen::Vector3d centre = LeavesCentre(in, leaves);
  for (size_t k = 0; k < fit.lights.size(); ++k) {
    if (fit.lights[k].type != LightType::kPoint) continue;
    std::vector<SceneLight> lights = fit.lights;
    if (screen.screen) {
      const Screened s = Screen(in, leaves, fit.lights, k, centre, o, screen);
      if (!(s.area_cost <= (1.0 - o.min_area_gain) * s.point_cost)) continue;
      lights[k] = s.area;
    } else {
      const Eigen::Vector3d aim = centre - lights[k].position_m.cast<double>();
      if (!(aim.norm() > 0.0)) continue;
      lights[k].type = LightType::kArea;
      lights[k].direction = aim.normalized().cast<float>();
    }
    RefitIfCheaper(in, leaves, o, std::move(lights), &fit);
  }
  return fit;
}

}  // namespace lumitree
