// Stage 2-3 of reconstruction (the thesis, §2.3; README.md, "Reconstruction"): every surface pixel
// of every train view unprojected by planar depth into a world point, binned into the leaves of a
// sparse octree. Each leaf keeps the mean of its points and all of its samples (colour + direction
// to camera); the points themselves are not kept (native/README.md, "Samples").
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "io/dataset.h"
#include "lightfield/leaf_normals.h"
#include "lightfield/leaf_surface.h"
#include "lightfield/octree.h"
#include "lightfield/sample.h"
#include "util/check.h"
#include "util/status.h"

namespace lumitree {

struct LightFieldOptions {
  // Leaf edge in metres; 0 = automatic: the median pixel footprint (depth / focal length) over
  // the train views' surface pixels, times `voxel_scale`.
  double voxel_m = 0.0;
  double voxel_scale = 1.0;
  int threads = 0;  // 0 = every core
  bool progress = true;
  LeafSurfaceOptions surface;

  Status Check() const;
};

struct LightFieldTimings {
  double load_s = 0.0;    // decode and validate the EXRs, unproject
  double octree_s = 0.0;  // voxel size, keys, sort, leaves
};

struct LightField {
  Octree octree{OctreeGrid(Eigen::Vector3d::Zero(), 1.0, 0), {}};
  std::vector<Eigen::Vector3f> leaf_position_m;  // mean of the unprojected points in each leaf
  std::vector<LeafSurface> leaf_surface;         // the surfel those points lie on
  // The neighbourhood planes' normals (lightfield/leaf_normals.h) with the default
  // NormalOptions, which the surfels fall back on and scene/global_fit.h reuses.
  LeafNormals neighbourhood_normals;
  std::vector<uint64_t> leaf_offset;  // leaf i owns samples [offset[i], offset[i + 1])
  std::vector<LightFieldSample> samples;
  double voxel_m = 0.0;
  size_t views = 0;

  size_t leaf_count() const { return leaf_position_m.size(); }
  std::span<const LightFieldSample> SamplesOf(size_t leaf) const {
    LUMITREE_DCHECK(leaf + 1 < leaf_offset.size() && leaf_offset[leaf + 1] <= samples.size());
    return {samples.data() + leaf_offset[leaf], samples.data() + leaf_offset[leaf + 1]};
  }
};

// The surface-sample mask (README.md, "Dataset"): alpha at or above the threshold, depth positive,
// finite and below the background sentinel.
inline bool IsSurfacePixel(float alpha, float depth_m, const Dataset& ds) {
  return alpha >= ds.alpha_threshold && depth_m > 0.0f && std::isfinite(depth_m) &&
         depth_m < ds.depth_background_sentinel;
}

Result<LightField> BuildLightField(const Dataset& dataset, const LightFieldOptions& options,
                                   LightFieldTimings* timings = nullptr);

}  // namespace lumitree
