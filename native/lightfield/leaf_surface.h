// Where a leaf's surface lies inside its voxel (native/README.md, "Geometry"): the plane through
// the mean of the leaf's unprojected points, with the normal of their best-fit plane, and the
// rectangle of that plane that the points cover. The renderer intersects each pixel's ray with
// these surfels, so silhouettes and occlusion edges fall where the cameras saw them rather than on
// voxel-sized squares.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "geometry/tangent_basis.h"
#include "lightfield/octree.h"

namespace lumitree {

struct LeafSurface {
  // The rectangle turns in its plane in steps of 90 / kAngleSteps degrees (a rectangle turned by
  // 90 degrees is a rectangle again), so that it can follow an edge of the surface that crosses
  // the voxel at any angle rather than overshoot it at its corners.
  static constexpr int kAngleSteps = 256;

  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // unit, world, on the cameras' side
  uint8_t angle_steps = 0;  // turn of the rectangle's axes about the normal
  // Covered rectangle in Basis(), metres from the leaf's mean point: u_min, u_max, v_min, v_max.
  Eigen::Vector4f extent_m = Eigen::Vector4f::Zero();

  TangentBasis Basis() const { return SurfelBasis(normal, angle_steps); }
  // The tangent basis of `normal` (geometry/tangent_basis.h) turned by `angle_steps`.
  static TangentBasis SurfelBasis(const Eigen::Vector3f& normal, uint8_t angle_steps);
};

struct LeafSurfaceOptions {
  // A side that meets a neighbouring surfel overlaps it by this fraction of the voxel edge, so
  // no crack opens between them. A side at an edge of the surface ends at the outermost point.
  double margin_voxels = 0.1;
  // A side narrower than this fraction of the voxel (one point, or a line of points from a
  // single view) is widened to it about its centre.
  double min_width_voxels = 0.5;
  // A leaf's own points give its normal when there are at least `min_points` of them and they
  // spread over the plane with a standard deviation of at least `min_spread_voxels` along both
  // of its axes (points spread evenly over a whole voxel have 0.29); otherwise the
  // neighbourhood's plane (lightfield/leaf_normals.h) does.
  int min_points = 5;
  double min_spread_voxels = 0.1;
  // How far to look for the next leaf of the same surface, in voxels.
  double max_reach_voxels = 4.0;
};

// The normal (quantised as the model stores it, so that the tangent offsets computed from it
// match the stored surfel) and covered rectangle of one leaf. `mean_m` is the mean of `points_m`;
// `towards_cameras` the sum of the samples' unit directions towards their cameras, which orients
// the normal.
LeafSurface FitLeafSurface(std::span<const Eigen::Vector3f> points_m, const Eigen::Vector3f& mean_m,
                           const Eigen::Vector3f& towards_cameras,
                           const Eigen::Vector3f& neighbourhood_normal, double voxel_m,
                           const LeafSurfaceOptions& options);

// Where the surface goes on past the points, the rectangle reaches its voxel's boundary (the
// bounds of the plane's section of the voxel, grown by the margin) or halfway to the next leaf of
// the same surface (plus the margin), so neighbouring surfels meet: leaves that few cameras saw,
// such as a far floor seen at grazing angles, lie several voxels apart. A side with no such leaf
// within `max_reach_voxels` is an edge of the surface (a silhouette, an occlusion boundary) and
// stays where the points end. Returns the leaf's new extent; `surfaces` are the fitted surfels
// of every leaf, unchanged.
Eigen::Vector4f ExtendTowardsNeighbours(const Octree& octree,
                                        std::span<const Eigen::Vector3f> leaf_position_m,
                                        std::span<const LeafSurface> surfaces, size_t leaf,
                                        const LeafSurfaceOptions& options);

// The offset of a point from the leaf's mean in the leaf's tangent basis, metres.
inline Eigen::Vector2f TangentOffset(const TangentBasis& basis, const Eigen::Vector3f& mean_m,
                                     const Eigen::Vector3f& point_m) {
  const Eigen::Vector3f d = point_m - mean_m;
  return {d.dot(basis.u), d.dot(basis.v)};
}

}  // namespace lumitree
