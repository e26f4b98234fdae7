// Where a leaf's surface lies inside its voxel (native/README.md, "Geometry"): the plane through
// the mean of the leaf's unprojected points, with the normal of their best-fit plane, and the
// rectangle of that plane that the points cover. The renderer intersects each pixel's ray with
// these surfels, so silhouettes and occlusion edges fall where the cameras saw them rather than on
// voxel-sized squares.
#pragma once

#include <span>

#include <Eigen/Core>

#include "geometry/tangent_basis.h"
#include "lightfield/octree.h"

namespace lumitree {

struct LeafSurface {
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // unit, world, on the cameras' side
  // Covered rectangle in the tangent basis of `normal` (geometry/tangent_basis.h), metres from
  // the leaf's mean point: u_min, u_max, v_min, v_max.
  Eigen::Vector4f extent_m = Eigen::Vector4f::Zero();
};

struct LeafSurfaceOptions {
  // Each side of the covered rectangle grows by this fraction of the voxel edge: the points are
  // pixel-centre hits, so the surface reaches a little past the outermost of them.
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
