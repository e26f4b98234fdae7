#include "scene/spot_light_try.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include "geometry/fibonacci_sphere.h"
#include "scene/shading_light_search.h"

namespace lumitree {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

struct Screened {
  SceneLight spot;
  double light_cost = 0.0, spot_cost = std::numeric_limits<double>::infinity();
  double Ratio() const { return light_cost > 0.0 ? spot_cost / light_cost : 1.0; }
};

// Light k as a spot light at `lights[k]`'s position: the cheapest axis and half-angle of the
// grid, against the light as it is, on `stride`.
Screened ScreenAt(const ShadingFitInput& in, std::span<const size_t> stride,
                  std::vector<SceneLight> lights, size_t k, const Eigen::Vector3d& centre,
                  const ShadingFitOptions& o, const SpotLightTryOptions& s) {
  Screened out;
  out.light_cost = LinearShadingCost(in, lights, stride, o.huber_scale);
  const Eigen::Vector3d aim = (centre - lights[k].position_m.cast<double>()).normalized();
  const double min_cos_off_aim = std::cos(s.max_axis_off_aim_deg * kDegToRad);
  lights[k].type = LightType::kSpot;
  lights[k].spot_blend = static_cast<float>(s.blend);
  for (size_t i = 0; i < s.directions; ++i) {
    const Eigen::Vector3d axis = FibonacciSphereDirection(i, s.directions);
    if (!(axis.dot(aim) >= min_cos_off_aim)) continue;
    lights[k].direction = axis.cast<float>();
    for (double half_deg = 5.0; half_deg < 89.0; half_deg += s.half_angle_step_deg) {
      lights[k].spot_cos_half_angle = static_cast<float>(std::cos(half_deg * kDegToRad));
      const double cost = LinearShadingCost(in, lights, stride, o.huber_scale);
      if (cost < out.spot_cost) out.spot_cost = cost, out.spot = lights[k];
    }
  }
  return out;
}

// Light k screened where `fit` put it and where the highlights did (in.lights): the point fit
// moves a light to make up for the cone it lacks. The screen with the lower ratio.
Screened Screen(const ShadingFitInput& in, std::span<const size_t> leaves,
                const std::vector<SceneLight>& lights, size_t k, const Eigen::Vector3d& centre,
                const ShadingFitOptions& o, const SpotLightTryOptions& s) {
  const std::vector<size_t> stride = LeafStride(leaves, s.screen_leaves);
  Screened best = ScreenAt(in, stride, lights, k, centre, o, s);
  std::vector<SceneLight> at_highlights = lights;
  at_highlights[k].position_m = in.lights[k].position_m;
  Screened there = ScreenAt(in, stride, at_highlights, k, centre, o, s);
  return there.Ratio() < best.Ratio() ? there : best;
}

}  // namespace

ShadingFitResult TrySpotLights(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadingFitOptions& o, ShadingFitResult fit,
                               const SpotLightTryOptions& s) {
  if (!fit.fitted || leaves.empty()) return fit;
  const Eigen::Vector3d centre = LeavesCentre(in, leaves);
  for (size_t k = 0; k < fit.lights.size(); ++k) {
    const LightType t = fit.lights[k].type;
    if (t != LightType::kPoint && t != LightType::kArea) continue;
    if (!((centre - fit.lights[k].position_m.cast<double>()).norm() > 0.0)) continue;
    const Screened screened = Screen(in, leaves, fit.lights, k, centre, o, s);
    if (!(screened.Ratio() <= s.max_screen_ratio)) continue;
    ShadingFitInput tried = in;
    std::vector<SceneLight> lights = fit.lights;
    lights[k] = screened.spot;
    tried.lights = lights;
    ShadingFitResult r = FitLightsToShading(tried, leaves, o);
    if (!r.fitted || !(r.cost_after <= (1.0 - o.min_area_gain) * fit.cost_after)) continue;
    r.cost_before = fit.cost_before;
    r.cost_as_points = fit.cost_as_points;
    fit = std::move(r);
  }
  return fit;
}

}  // namespace lumitree
