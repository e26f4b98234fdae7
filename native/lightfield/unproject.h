// Stage 2 of reconstruction (the thesis, §2.3): a train view's surface pixels unprojected by
// planar depth into samples. A sample keeps its distance to the camera instead of its point
// (lightfield/sample.h), and the build recomputes the point from it (native/README.md,
// "Samples").
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "io/dataset.h"
#include "lightfield/octree.h"
#include "lightfield/sample.h"
#include "util/status.h"

namespace lumitree {

// A train view's camera as the build needs it: where a sample's point is recomputed from (its
// eye, the sample's direction and distance), and its pixel footprint.
struct ViewCamera {
  Eigen::Vector3d eye_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d forward = -Eigen::Vector3d::UnitZ();  // the optical axis, world frame
  double focal_px = 1.0;
};

// Indexed by frame index (a sample's view()).
std::vector<ViewCamera> CamerasOf(const Dataset& ds);

// The world point a sample was seen at, before its leaf is built. Defined once, out of line and
// in scalar arithmetic: the bounds, the keys and the buckets recompute it in several places that
// must agree to the bit, and inlined Eigen expressions were seen to round differently from one
// call site to the next (a point 1 ulp outside the bounds had no key).
Eigen::Vector3f PointOf(const LightFieldSample& s, const ViewCamera& c);

// Planar depth over focal length: the pixel's width on the surface, metres. Out of line for the
// same reason: both builds take the median of these and must find the same voxel.
float FootprintOf(const LightFieldSample& s, const ViewCamera& c);

// The key of the leaf the sample's point lies in. The grid must cover every sample's point.
uint64_t LeafKeyOf(const LightFieldSample& s, const std::vector<ViewCamera>& cameras,
                   const OctreeGrid& grid);

// The surface-sample mask (README.md, "Dataset"): alpha at or above the threshold, depth positive,
// finite and below the background sentinel.
inline bool IsSurfacePixel(float alpha, float depth_m, const Dataset& ds) {
  return alpha >= ds.alpha_threshold && depth_m > 0.0f && std::isfinite(depth_m) &&
         depth_m < ds.depth_background_sentinel;
}

struct ViewSamples {
  std::vector<LightFieldSample> sample;  // in pixel order
  Eigen::AlignedBox3d bounds;            // of the samples' recomputed points
  Status status = Status::Ok();
};

ViewSamples UnprojectView(const Dataset& ds, const DatasetFrame& frame, const ViewCamera& camera);

}  // namespace lumitree
