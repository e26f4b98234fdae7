#include "scene/spot_light_try.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include "scene/shading_light_search.h"

namespace lumitree {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Light k's cone as the leaves it lights draw it, from where the light stands.
struct ConeGuess {
  bool found = false;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double half_angle_deg = 0.0;
};

// The leaves of `stride` that light k lights: where the point fit's other terms (`c`, the
// linear fit's coefficients with `lights`: light from elsewhere, the other lights) leave at
// least options.min_lit_share of what light k predicts. The axis is the mean of the directions
// from the light to them, each weighted by the solid angle its leaf subtends (cos / d^2), so
// that a cone's lit ellipse on a tilted floor centres on its axis; the half-angle, the widest
// of them off that axis.
ConeGuess GuessCone(const ShadingFitInput& in, std::span<const size_t> stride,
                    std::span<const SceneLight> lights, size_t k, const ShadingCoefficients& c,
                    const SpotLightTryOptions& s) {
  const Eigen::Vector3d light_m = lights[k].position_m.cast<double>();
  std::vector<Eigen::Vector3d> lit;
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (size_t i : stride) {
    const uint16_t m = in.leaf_material[i];
    if (!((in.visible_lights[i] >> k) & 1u) || m >= c.material_slot.size()) continue;
    const int slot = c.material_slot[m];
    if (slot < 0) continue;
    const Eigen::Vector3d p = in.position_m[i].cast<double>(), n = in.normal[i].cast<double>();
    const Eigen::Vector3d own = c.a[slot][1 + k] * ShadingFalloff(lights[k], p, n);
    if (!(own.sum() > 0.0)) continue;
    Eigen::Vector3d rest = c.a[slot][0];
    for (size_t j = 0; j < lights.size(); ++j) {
      if (j != k && ((in.visible_lights[i] >> j) & 1u))
        rest += c.a[slot][1 + j] * ShadingFalloff(lights[j], p, n);
    }
    if (!((in.background_rgb[i].cast<double>() - rest).sum() >= s.min_lit_share * own.sum()))
      continue;
    const Eigen::Vector3d d = p - light_m;
    const double dist2 = d.squaredNorm();
    const Eigen::Vector3d u = d / std::sqrt(dist2);
    lit.push_back(u);
    weighted += std::max(0.0, -n.dot(u)) / dist2 * u;
  }
  ConeGuess g;
  if (lit.empty() || !(weighted.norm() > 0.0)) return g;
  g.found = true;
  g.axis = weighted.normalized();
  double widest_rad = 0.0;
  for (const Eigen::Vector3d& u : lit)
    widest_rad = std::max(widest_rad, std::acos(std::clamp(u.dot(g.axis), -1.0, 1.0)));
  g.half_angle_deg = widest_rad / kDegToRad;
  return g;
}

struct Screened {
  SceneLight spot;
  double light_cost = 0.0, spot_cost = std::numeric_limits<double>::infinity();
  double Ratio() const { return light_cost > 0.0 ? spot_cost / light_cost : 1.0; }
};

// Light k as the spot of its guessed cone from where `lights` put it, at Blender's default
// blend, its half-angle scanned about the guess; each costed by the linear fit on `stride`,
// against the light as it is.
Screened ScreenAt(const ShadingFitInput& in, std::span<const size_t> stride,
                  std::vector<SceneLight> lights, size_t k, const ShadingFitOptions& o,
                  const SpotLightTryOptions& s) {
  Screened out;
  // The light as it is: one linear fit for both the guess and its cost (LinearShadingCost's).
  ShadingFitInput with = in;
  with.lights = lights;
  ShadingSearchOptions so;
  so.huber_scale = o.huber_scale;
  so.reweightings = 1;
  const ShadingCoefficients c = FitShadingCoefficients(with, stride, so);
  const ConeGuess g = GuessCone(in, stride, lights, k, c, s);
  if (!g.found || !(g.half_angle_deg <= s.max_half_angle_deg)) return out;
  out.light_cost = ShadingCostOf(with, c, stride, so);
  lights[k].type = LightType::kSpot;
  lights[k].direction = g.axis.cast<float>();
  lights[k].spot_blend = static_cast<float>(s.blend);
  double best_deg = g.half_angle_deg;
  const auto try_half_angle = [&](double half_deg) {
    if (!(half_deg > 1.0 && half_deg < 89.0)) return;
    lights[k].spot_cos_half_angle = static_cast<float>(std::cos(half_deg * kDegToRad));
    const double cost = LinearShadingCost(in, lights, stride, o.huber_scale);
    if (cost < out.spot_cost) out.spot_cost = cost, out.spot = lights[k], best_deg = half_deg;
  };
  // Every half-angle tried is the guess's plus a whole number of degrees.
  for (double step = s.half_angle_scan_deg; g.half_angle_deg + step > 1.0;
       step -= s.coarse_step_deg)
    try_half_angle(g.half_angle_deg + step);
  const double coarse_best_deg = best_deg;
  for (double step = 1.0; step < s.coarse_step_deg; step += 1.0) {
    try_half_angle(coarse_best_deg - step);
    try_half_angle(coarse_best_deg + step);
  }
  return out;
}

// Light k screened where the shading put it and where the highlights did (in.lights): the
// point fit moves a light to make up for the cone it lacks, and the lit leaves then draw the
// cone off its axis. The screen with the lower ratio.
Screened Screen(const ShadingFitInput& in, std::span<const size_t> leaves,
                const std::vector<SceneLight>& lights, size_t k, const ShadingFitOptions& o,
                const SpotLightTryOptions& s) {
  const std::vector<size_t> stride = LeafStride(leaves, s.screen_leaves);
  const Screened moved = ScreenAt(in, stride, lights, k, o, s);
  std::vector<SceneLight> at_highlights = lights;
  at_highlights[k].position_m = in.lights[k].position_m;
  const Screened there = ScreenAt(in, stride, at_highlights, k, o, s);
  return there.Ratio() < moved.Ratio() ? there : moved;
}

}  // namespace

ShadingFitResult TrySpotLights(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadingFitOptions& o, ShadingFitResult fit,
                               const SpotLightTryOptions& s) {
  if (!fit.fitted || leaves.empty()) return fit;
  for (size_t k = 0; k < fit.lights.size(); ++k) {
    const LightType t = fit.lights[k].type;
    if (t != LightType::kPoint && t != LightType::kArea) continue;
    const Screened screened = Screen(in, leaves, fit.lights, k, o, s);
    if (!(screened.Ratio() <= s.max_screen_ratio)) continue;
    std::vector<SceneLight> lights = fit.lights;
    lights[k] = screened.spot;
    RefitIfCheaper(in, leaves, o, std::move(lights), &fit);
  }
  return fit;
}

}  // namespace lumitree
