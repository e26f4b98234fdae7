#include "lightfield/leaf_surface.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "geometry/octahedral.h"

namespace lumitree {
namespace {

// The best-fit plane's normal: the covariance's least principal axis, when the points spread
// over the plane in both directions. Points along a line (one camera's pixels), a handful of
// points, or points bunched in a corner of the voxel do not fix a plane; then the neighbourhood's
// normal stands in.
Eigen::Vector3f PlaneNormal(std::span<const Eigen::Vector3f> points_m,
                            const Eigen::Vector3f& mean_m,
                            const Eigen::Vector3f& neighbourhood_normal, double voxel_m,
                            const LeafSurfaceOptions& options) {
  if (points_m.size() < static_cast<size_t>(options.min_points)) return neighbourhood_normal;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points_m) {
    const Eigen::Vector3d d = (p - mean_m).cast<double>();
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(points_m.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // ascending eigenvalues
  const double spread = options.min_spread_voxels * voxel_m;
  if (!(eig.eigenvalues()(1) >= spread * spread)) return neighbourhood_normal;
  return eig.eigenvectors().col(0).normalized().cast<float>();
}

// Widens [lo, hi] about its centre to at least `width`.
void Widen(float* lo, float* hi, float width) {
  if (*hi - *lo >= width) return;
  const float mid = 0.5f * (*lo + *hi);
  *lo = mid - 0.5f * width;
  *hi = mid + 0.5f * width;
}

// Bounds in the tangent basis (about `mean`) of the plane's section of `box`: the points where
// the plane crosses the box's 12 edges. Inverted (min > max) when the plane misses the box.
Eigen::Vector4f SectionBounds(const Eigen::AlignedBox3d& box, const Eigen::Vector3f& mean,
                              const Eigen::Vector3f& normal, const TangentBasis& basis) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  Eigen::Vector4f b(kInf, -kInf, kInf, -kInf);
  const Eigen::Vector3d n = normal.cast<double>(), m = mean.cast<double>();
  const Eigen::Vector3d size = box.max() - box.min();
  for (int axis = 0; axis < 3; ++axis) {
    const double along = n(axis) * size(axis);
    if (std::abs(along) < 1e-12) continue;
    for (int corner = 0; corner < 4; ++corner) {
      // The edge along `axis` whose other two coordinates are the box's min or max.
      Eigen::Vector3d x = box.min();
      const int o1 = (axis + 1) % 3, o2 = (axis + 2) % 3;
      if (corner & 1) x(o1) = box.max()(o1);
      if (corner & 2) x(o2) = box.max()(o2);
      const double t = n.dot(m - x) / along;
      if (t < 0.0 || t > 1.0) continue;
      x(axis) += t * size(axis);
      const Eigen::Vector2f uv = TangentOffset(basis, mean, x.cast<float>());
      b = Eigen::Vector4f(std::min(b(0), uv.x()), std::max(b(1), uv.x()), std::min(b(2), uv.y()),
                          std::max(b(3), uv.y()));
    }
  }
  return b;
}

// How far along tangent direction `dir` the next leaf of the same surface lies (the distance
// of its mean point along `dir`): the first leaf met by probes stepping away from the mean, on the
// plane, half a voxel to either side of it along the normal (a curved surface) and half a voxel
// aside (sparse leaves off the probe's line). Same surface: a normal within 45 degrees and a mean
// within half a voxel plus the probe's distance / 4 of the plane (a curved surface's sag); and
// beyond: its mean at least half a voxel further along `dir`.
std::optional<float> NeighbourDistance(const Octree& octree,
                                       std::span<const Eigen::Vector3f> leaf_position_m,
                                       std::span<const LeafSurface> surfaces, size_t leaf,
                                       const Eigen::Vector3f& dir, const Eigen::Vector3f& aside,
                                       const LeafSurfaceOptions& options) {
  const double voxel = octree.grid().voxel_m();
  const uint64_t key = octree.keys()[leaf];
  const Eigen::Vector3f& mean = leaf_position_m[leaf];
  const Eigen::Vector3d n = surfaces[leaf].normal.cast<double>();
  for (double reach = 0.5; reach <= options.max_reach_voxels; reach += 0.5) {
    const Eigen::Vector3d q = (mean + static_cast<float>(reach * voxel) * dir).cast<double>();
    for (double off_n : {0.0, -0.5, 0.5}) {
      for (double off_a : {0.0, -0.5, 0.5}) {
        const Eigen::Vector3d probe = q + voxel * (off_n * n + off_a * aside.cast<double>());
        const auto k = octree.grid().KeyOf(probe);
        if (!k || *k == key) continue;
        const auto j = octree.FindKeyNear(*k, leaf);
        if (!j) continue;
        const Eigen::Vector3f d = leaf_position_m[*j] - mean;
        const bool same_surface =
            surfaces[*j].normal.dot(surfaces[leaf].normal) > 0.7071f &&
            std::abs(d.dot(surfaces[leaf].normal)) <= (0.5 + reach / 4) * voxel;
        // A leaf beside this one (along an edge of the surface) is not beyond this side.
        const bool beyond = d.dot(dir) >= 0.5 * voxel;
        if (same_surface && beyond) return d.dot(dir);
      }
    }
  }
  return std::nullopt;
}

// The turns TightestTurn tries, every 8th step, and their cosines and sines, taken once.
constexpr int kTurnStride = 8;
constexpr int kTurns = LeafSurface::kAngleSteps / kTurnStride;
struct TurnTable {
  float cos[kTurns], sin[kTurns];
  TurnTable() {
    for (int k = 0; k < kTurns; ++k) {
      const float a = static_cast<float>(k * kTurnStride) *
                      static_cast<float>(std::numbers::pi / 2 / LeafSurface::kAngleSteps);
      cos[k] = std::cos(a);
      sin[k] = std::sin(a);
    }
  }
};

// The turn of the rectangle (in LeafSurface::kAngleSteps) whose bounding box of the points has
// the least area, searched in steps of 8; ties keep the smaller turn. Every turn's box grows
// point by point, so the inner loop runs across the turns, which the compiler vectorises.
uint8_t TightestTurn(std::span<const Eigen::Vector3f> points_m, const Eigen::Vector3f& mean_m,
                     const Eigen::Vector3f& normal) {
  if (points_m.size() < 3) return 0;
  static const TurnTable turn;
  const TangentBasis basis = TangentBasisOf(normal);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  float lo_u[kTurns], hi_u[kTurns], lo_v[kTurns], hi_v[kTurns];
  std::fill(lo_u, lo_u + kTurns, kInf);
  std::fill(lo_v, lo_v + kTurns, kInf);
  std::fill(hi_u, hi_u + kTurns, -kInf);
  std::fill(hi_v, hi_v + kTurns, -kInf);
  for (const auto& p : points_m) {
    const Eigen::Vector2f q = TangentOffset(basis, mean_m, p);
    const float x = q.x(), y = q.y();
    for (int k = 0; k < kTurns; ++k) {
      const float c = turn.cos[k], s = turn.sin[k];
      const float ru = c * x + s * y, rv = -s * x + c * y;
      lo_u[k] = ru < lo_u[k] ? ru : lo_u[k];
      lo_v[k] = rv < lo_v[k] ? rv : lo_v[k];
      hi_u[k] = hi_u[k] < ru ? ru : hi_u[k];
      hi_v[k] = hi_v[k] < rv ? rv : hi_v[k];
    }
  }
  int best = 0;
  float best_area = kInf;
  for (int k = 0; k < kTurns; ++k) {
    const float area = (hi_u[k] - lo_u[k]) * (hi_v[k] - lo_v[k]);
    if (area < best_area) {
      best_area = area;
      best = k * kTurnStride;
    }
  }
  return static_cast<uint8_t>(best);
}

}  // namespace

TangentBasis LeafSurface::SurfelBasis(const Eigen::Vector3f& normal, uint8_t angle_steps) {
  const TangentBasis b = TangentBasisOf(normal);
  if (angle_steps == 0) return b;
  const float a = angle_steps * static_cast<float>(std::numbers::pi / 2 / kAngleSteps);
  const float c = std::cos(a), s = std::sin(a);
  return {c * b.u + s * b.v, -s * b.u + c * b.v};
}

Eigen::Vector4f ExtendTowardsNeighbours(const Octree& octree,
                                        std::span<const Eigen::Vector3f> leaf_position_m,
                                        std::span<const LeafSurface> surfaces, size_t leaf,
                                        const LeafSurfaceOptions& options) {
  const double voxel = octree.grid().voxel_m();
  const float margin = static_cast<float>(options.margin_voxels * voxel);
  const TangentBasis basis = surfaces[leaf].Basis();
  const Eigen::Vector3f dirs[4] = {-basis.u, basis.u, -basis.v, basis.v};
  Eigen::Vector4f extent = surfaces[leaf].extent_m;
  Eigen::AlignedBox3d cell = octree.grid().CellBox(octree.keys()[leaf]);
  cell.min().array() -= options.margin_voxels * voxel;
  cell.max().array() += options.margin_voxels * voxel;
  const Eigen::Vector4f section =
      SectionBounds(cell, leaf_position_m[leaf], surfaces[leaf].normal, basis);
  for (int side = 0; side < 4; ++side) {
    const Eigen::Vector3f& aside = side < 2 ? basis.v : basis.u;
    const auto d =
        NeighbourDistance(octree, leaf_position_m, surfaces, leaf, dirs[side], aside, options);
    if (!d || !(*d > 0.0f)) continue;
    // To the voxel's own boundary, or halfway to a neighbour further off; only ever growing, as
    // the points may already reach further.
    float reach = 0.5f * *d + margin;
    if (section(0) <= section(1))
      reach = std::max(reach, side % 2 == 0 ? -section(side) : section(side));
    extent(side) = side % 2 == 0 ? std::min(extent(side), -reach) : std::max(extent(side), reach);
  }
  return extent;
}

LeafSurface FitLeafSurface(std::span<const Eigen::Vector3f> points_m, const Eigen::Vector3f& mean_m,
                           const Eigen::Vector3f& towards_cameras,
                           const Eigen::Vector3f& neighbourhood_normal, double voxel_m,
                           const LeafSurfaceOptions& options) {
  LeafSurface s;
  s.normal = PlaneNormal(points_m, mean_m, neighbourhood_normal, voxel_m, options);
  if (s.normal.dot(towards_cameras) < 0.0f) s.normal = -s.normal;
  s.normal = DecodeOctahedral(EncodeOctahedral(s.normal));  // as the model will store it
  s.angle_steps = TightestTurn(points_m, mean_m, s.normal);
  const TangentBasis basis = s.Basis();
  float u0 = 0.0f, u1 = 0.0f, v0 = 0.0f, v1 = 0.0f;
  for (const auto& p : points_m) {
    const Eigen::Vector2f uv = TangentOffset(basis, mean_m, p);
    u0 = std::min(u0, uv.x());
    u1 = std::max(u1, uv.x());
    v0 = std::min(v0, uv.y());
    v1 = std::max(v1, uv.y());
  }
  const float min_width = static_cast<float>(options.min_width_voxels * voxel_m);
  Widen(&u0, &u1, min_width);
  Widen(&v0, &v1, min_width);
  s.extent_m = Eigen::Vector4f(u0, u1, v0, v1);
  return s;
}

}  // namespace lumitree
