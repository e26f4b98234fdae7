#include "scene/penumbra_size.h"

#include <cmath>
#include <numbers>

#include "geometry/tangent_basis.h"
#include "scene/shading_light_search.h"
#include "util/parallel.h"

namespace lumitree {
namespace {

// Point j of n on the unit disc: Vogel's spiral, radius sqrt((j + 0.5) / n), turned by the
// golden angle from the one before, so the points cover the disc evenly.
Eigen::Vector2d VogelPoint(int j, int n) {
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  const double r = std::sqrt((j + 0.5) / n), a = golden * j;
  return {r * std::cos(a), r * std::sin(a)};
}

// The rim points that tell whether a leaf may lie in a penumbra at all.
constexpr int kRimPoints = 4;

}  // namespace

double DiscShareSeen(const ShadowRays& rays, const ShadingFitInput& in, size_t i,
                     const SceneLight& light, double radius_m, int disc_points, bool rim) {
  const Eigen::Vector3d n = in.normal[i].cast<double>();
  const Eigen::Vector3d start = rays.StartOf(i, n);
  const Eigen::Vector3d centre = light.position_m.cast<double>();
  // The disc's plane: an area light's own; a sphere's silhouette faces the leaf.
  const Eigen::Vector3f facing = light.type == LightType::kArea
                                     ? light.direction
                                     : (light.position_m - in.position_m[i]).normalized();
  const TangentBasis t = TangentBasisOf(facing);
  int seen = 0;
  for (int j = 0; j < disc_points; ++j) {
    const double a = 2.0 * std::numbers::pi * j / disc_points;
    const Eigen::Vector2d q =
        radius_m * (rim ? Eigen::Vector2d(std::cos(a), std::sin(a)) : VogelPoint(j, disc_points));
    const Eigen::Vector3d target = centre + q.x() * t.u.cast<double>() + q.y() * t.v.cast<double>();
    const Eigen::Vector3d d = target - start;
    const double dist = d.norm();
    if (!(dist > 0.0) || !(n.dot(d) > 0.0)) continue;  // behind the leaf's surface
    seen += !rays.Blocked(i, start, d / dist, dist);
  }
  return static_cast<double>(seen) / disc_points;
}

namespace {

// The leaves of `leaves` that may lie in light k's penumbra at radius `widest_m`: those where a
// point on the rim of that disc is seen otherwise than the light's centre (`bit`). The others
// keep their bit at every radius no wider.
std::vector<size_t> PenumbraLeaves(const ShadowRays& rays, const ShadingFitInput& in,
                                   std::span<const size_t> leaves, size_t k, double widest_m,
                                   int threads) {
  const SceneLight& light = in.lights[k];
  std::vector<uint8_t> on_edge(leaves.size(), 0);
  ParallelFor(leaves.size(), threads, [&](size_t j) {
    const size_t i = leaves[j];
    if (!(ShadingFalloff(light, in.position_m[i].cast<double>(), in.normal[i].cast<double>()) >
          0.0))
      return;
    const double bit = (in.visible_lights[i] >> k) & 1u;
    on_edge[j] = DiscShareSeen(rays, in, i, light, widest_m, kRimPoints, /*rim=*/true) != bit;
  });
  std::vector<size_t> edge;
  for (size_t j = 0; j < leaves.size(); ++j) {
    if (on_edge[j]) edge.push_back(leaves[j]);
  }
  return edge;
}

}  // namespace

PenumbraSize SizeFromPenumbrae(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadowRays& rays, size_t k, const ShadingFitOptions& o,
                               const PenumbraOptions& p) {
  PenumbraSize out;
  const SceneLight& light = in.lights[k];
  if (!light.has_position() || leaves.empty()) return out;
  const size_t nl = in.lights.size();
  const double distance = (light.position_m.cast<double>() - LeavesCentre(in, leaves)).norm();
  // The shares as the bits have them; light k's replaced for each radius.
  std::vector<float> share(in.position_m.size() * nl, 0.0f);
  for (size_t i : leaves) {
    for (size_t j = 0; j < nl; ++j) share[i * nl + j] = (in.visible_lights[i] >> j) & 1u;
  }
  ShadingFitInput with = in;
  with.visible_share = share;
  const std::vector<size_t> edge = PenumbraLeaves(
      rays, in, leaves, k, distance * std::tan(p.angular_radii_rad.back()), o.solver.threads);
  out.penumbra_leaves = edge.size();
  out.cost_point = LinearShadingCost(with, in.lights, leaves, o.huber_scale);
  if (edge.empty()) return out;
  const auto cost_at = [&](double r) {
    ParallelFor(edge.size(), o.solver.threads, [&](size_t j) {
      const size_t i = edge[j];
      share[i * nl + k] = static_cast<float>(DiscShareSeen(rays, in, i, light, r, p.disc_points));
    });
    return LinearShadingCost(with, in.lights, leaves, o.huber_scale);
  };
  // The grid, from the smallest radius up until the cost has risen twice in a row past the best
  // (a light whose penumbrae are narrower than the grid's first radius costs more at every
  // radius), then the best radius refined by halving the step about it.
  double best_cost = out.cost_point, best_radius = 0.0;
  int rises = 0;
  for (double beta : p.angular_radii_rad) {
    const double r = distance * std::tan(beta), cost = cost_at(r);
    rises = cost < best_cost ? 0 : rises + 1;
    if (cost < best_cost) best_cost = cost, best_radius = r;
    if (rises == 2) break;
  }
  // A grid that gains less than half of min_gain will not reach it by refining.
  const bool promising = best_cost <= (1.0 - 0.5 * p.min_gain) * out.cost_point;
  double step = 0.25 * best_radius;
  for (int round = 0; round < p.refine_rounds && promising; ++round, step *= 0.5) {
    for (double r : {best_radius - step, best_radius + step}) {
      const double cost = cost_at(r);
      if (cost < best_cost) best_cost = cost, best_radius = r;
    }
  }
  out.cost_sized = best_cost;
  out.measured = best_radius > 0.0 && best_cost <= (1.0 - p.min_gain) * out.cost_point;
  out.radius_m = out.measured ? best_radius : 0.0;
  return out;
}

}  // namespace lumitree
