#include "scene/penumbra_size.h"

#include <algorithm>
#include <cmath>
#include <limits>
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

// Whether leaf i, whose shadow rays start at `start` off its surface of normal `n`, sees
// `target`: in front of its surface and not blocked.
bool SeesPoint(const ShadowRays& rays, size_t i, const Eigen::Vector3d& n,
               const Eigen::Vector3d& start, const Eigen::Vector3d& target) {
  const Eigen::Vector3d d = target - start;
  const double dist = d.norm();
  if (!(dist > 0.0) || !(n.dot(d) > 0.0)) return false;  // behind the leaf's surface
  return !rays.Blocked(i, start, d / dist, dist);
}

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
    seen += SeesPoint(rays, i, n, start, target);
  }
  return static_cast<double>(seen) / disc_points;
}

double RectangleShareSeen(const ShadowRays& rays, const ShadingFitInput& in, size_t i,
                          const SceneLight& light, const Eigen::Vector3f& long_axis,
                          double half_long_m, double half_short_m, int points) {
  const Eigen::Vector3d n = in.normal[i].cast<double>();
  const Eigen::Vector3d start = rays.StartOf(i, n);
  const Eigen::Vector3d centre = light.position_m.cast<double>();
  const Eigen::Vector3d u = long_axis.cast<double>();
  const Eigen::Vector3d v = light.direction.cast<double>().cross(u).normalized();
  // Cells as near square as the counts allow, so that a long side gets its share of points.
  const double aspect = half_long_m / std::max(half_short_m, 1e-9);
  const int across = std::max(2, static_cast<int>(std::lround(std::sqrt(points / aspect))));
  const int along = std::max(2, static_cast<int>(std::lround(double(points) / across)));
  int seen = 0;
  for (int a = 0; a < along; ++a) {
    for (int b = 0; b < across; ++b) {
      const double x = ((a + 0.5) / along * 2.0 - 1.0) * half_long_m;
      const double y = ((b + 0.5) / across * 2.0 - 1.0) * half_short_m;
      seen += SeesPoint(rays, i, n, start, centre + x * u + y * v);
    }
  }
  return static_cast<double>(seen) / (along * across);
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

// The linear shading fit's cost on `leaves`, with light k's share on some leaves set by a
// caller and every other share as the visibility bits have it.
class ShareCost {
 public:
  ShareCost(const ShadingFitInput& in, std::span<const size_t> leaves, size_t k,
            const ShadingFitOptions& o)
      : with_(in), leaves_(leaves), k_(k), lights_(in.lights.size()), o_(o) {
    share_.assign(in.position_m.size() * lights_, 0.0f);
    for (size_t i : leaves) {
      for (size_t j = 0; j < lights_; ++j)
        share_[i * lights_ + j] = (in.visible_lights[i] >> j) & 1u;
    }
    with_.visible_share = share_;
  }
  ShareCost(const ShareCost&) = delete;  // with_ points into share_
  // With light k's share on each of `edge` from share_of(i) (in parallel).
  template <typename ShareOf>
  double operator()(std::span<const size_t> edge, ShareOf&& share_of) {
    ParallelFor(edge.size(), o_.solver.threads, [&](size_t j) {
      share_[edge[j] * lights_ + k_] = static_cast<float>(share_of(edge[j]));
    });
    return Bits();
  }
  double Bits() const { return LinearShadingCost(with_, with_.lights, leaves_, o_.huber_scale); }

 private:
  ShadingFitInput with_;
  std::span<const size_t> leaves_;
  size_t k_, lights_;
  const ShadingFitOptions& o_;
  std::vector<float> share_;
};

// The leaves that may lie in the penumbra of a rectangle of the disc's area (radius_m), of any
// aspect tried: those of the disc's own search (`edge`, whose shares it changed) and those a
// disc as wide as the largest rectangle's half-diagonal finds.
std::vector<size_t> RectangleLeaves(const ShadowRays& rays, const ShadingFitInput& in,
                                    std::span<const size_t> leaves, size_t k, double radius_m,
                                    const PenumbraOptions& p, const ShadingFitOptions& o,
                                    std::span<const size_t> edge) {
  // The refinement lengthens each side by at most 1.25 x 1.25^(1/2) x ... < 1.6 times.
  constexpr double kLargestAreaScale = 1.6 * 1.6;
  const double aspect = p.rectangle_aspects.back();
  const double half_diagonal_m = 0.5 * radius_m * std::sqrt(std::numbers::pi * kLargestAreaScale) *
                                 std::sqrt(aspect + 1.0 / aspect);
  std::vector<size_t> out = PenumbraLeaves(rays, in, leaves, k, half_diagonal_m, o.solver.threads);
  out.insert(out.end(), edge.begin(), edge.end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The rectangle whose penumbrae explain the shading best: over a grid of aspects and turns at
// the disc's area (radius_m), then refined by halving steps about the best, its turn and each
// side on its own (a shadow edge along one side is blurred by the other side's length).
PenumbraRectangle FitRectangle(const ShadowRays& rays, const ShadingFitInput& in,
                               std::span<const size_t> edge, size_t k, double radius_m,
                               const PenumbraOptions& p, ShareCost* cost_of) {
  const SceneLight& light = in.lights[k];
  const TangentBasis t = TangentBasisOf(light.direction);
  struct Shape {
    double turn_rad, long_m, short_m;
    Eigen::Vector3f Axis(const TangentBasis& t) const {
      return std::cos(turn_rad) * t.u + std::sin(turn_rad) * t.v;
    }
  };
  const auto cost = [&](const Shape& s) {
    return (*cost_of)(edge, [&](size_t i) {
      return RectangleShareSeen(rays, in, i, light, s.Axis(t), 0.5 * s.long_m, 0.5 * s.short_m,
                                p.rectangle_points);
    });
  };
  const double area = std::numbers::pi * radius_m * radius_m;
  Shape best{0.0, 2.0 * radius_m, 2.0 * radius_m};
  double best_cost = std::numeric_limits<double>::infinity();
  const double turn_step = std::numbers::pi / p.rectangle_turns;
  for (double aspect : p.rectangle_aspects) {
    for (int j = 0; j < p.rectangle_turns; ++j) {
      const Shape s{j * turn_step, std::sqrt(area * aspect), std::sqrt(area / aspect)};
      const double c = cost(s);
      if (c < best_cost) best_cost = c, best = s;
    }
  }
  double turn = 0.5 * turn_step, scale = 1.25;
  for (int round = 0; round < p.rectangle_refine_rounds; ++round) {
    const Shape b = best;
    for (const Shape& s : {Shape{b.turn_rad - turn, b.long_m, b.short_m},
                           Shape{b.turn_rad + turn, b.long_m, b.short_m},
                           Shape{b.turn_rad, b.long_m / scale, b.short_m},
                           Shape{b.turn_rad, b.long_m * scale, b.short_m},
                           Shape{b.turn_rad, b.long_m, b.short_m / scale},
                           Shape{b.turn_rad, b.long_m, b.short_m * scale}}) {
      const double c = cost(s);
      if (c < best_cost) best_cost = c, best = s;
    }
    turn *= 0.5, scale = std::sqrt(scale);
  }
  if (best.short_m > best.long_m) {
    std::swap(best.long_m, best.short_m);
    best.turn_rad += 0.5 * std::numbers::pi;
  }
  // Against the square of the same area, traced to as many points: the disc's own cost, on
  // its fewer points, is no measure of the shape.
  const double side_m = std::sqrt(best.long_m * best.short_m);
  PenumbraRectangle r;
  r.tried = true;
  r.cost = best_cost;
  r.cost_square = cost(Shape{best.turn_rad, side_m, side_m});
  r.measured = best.long_m >= p.min_rectangle_aspect * best.short_m &&
               best_cost <= (1.0 - p.min_rectangle_gain) * r.cost_square;
  r.long_m = best.long_m;
  r.short_m = best.short_m;
  r.long_axis = best.Axis(t);
  return r;
}

}  // namespace

PenumbraSize SizeFromPenumbrae(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadowRays& rays, size_t k, const ShadingFitOptions& o,
                               const PenumbraOptions& p) {
  PenumbraSize out;
  const SceneLight& light = in.lights[k];
  if (!light.has_position() || leaves.empty()) return out;
  const double distance = (light.position_m.cast<double>() - LeavesCentre(in, leaves)).norm();
  ShareCost cost_of(in, leaves, k, o);
  const std::vector<size_t> edge = PenumbraLeaves(
      rays, in, leaves, k, distance * std::tan(p.angular_radii_rad.back()), o.solver.threads);
  out.penumbra_leaves = edge.size();
  out.cost_point = cost_of.Bits();
  if (edge.empty()) return out;
  const auto cost_at = [&](double r) {
    return cost_of(edge,
                   [&](size_t i) { return DiscShareSeen(rays, in, i, light, r, p.disc_points); });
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
  if (out.measured && light.type == LightType::kArea) {
    out.rectangle =
        FitRectangle(rays, in, RectangleLeaves(rays, in, leaves, k, out.radius_m, p, o, edge), k,
                     out.radius_m, p, &cost_of);
  }
  return out;
}

}  // namespace lumitree
