// Stage 2-3 of reconstruction (the thesis, §2.3; README.md, "Reconstruction"): every surface pixel
// of every train view unprojected by planar depth into a world point, binned into the leaves of a
// sparse octree. Each leaf keeps the mean of its points and all of its samples (colour + direction
// to camera); the points themselves are not kept (native/README.md, "Samples").
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "io/dataset.h"
#include "lightfield/leaf_normals.h"
#include "lightfield/leaf_surface.h"
#include "lightfield/octree.h"
#include "lightfield/sample.h"
#include "lightfield/sample_buckets.h"
#include "lightfield/unproject.h"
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
  // Views decoded at once, in each of the two batches in flight (one decoding while the one
  // before is handed on); 0 = 4 per thread. Any value gives the same samples in the same order.
  int decode_batch_views = 0;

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
  // The sum of each leaf's samples' directions towards the cameras, in sample order (what the
  // normals orient by); filled by both builds.
  std::vector<Eigen::Vector3f> leaf_towards_cameras;
  // The neighbourhood planes' normals (lightfield/leaf_normals.h) with the default
  // NormalOptions, which the surfels fall back on and scene/global_fit.h reuses.
  LeafNormals neighbourhood_normals;
  std::vector<uint64_t> leaf_offset;  // leaf i owns samples [offset[i], offset[i + 1])
  // Every sample, or with `buckets` the samples of the bucket in memory, which start at
  // `samples_begin` (mutable: the bucket in memory is a cache of files the light field owns).
  mutable std::vector<LightFieldSample> samples;
  mutable uint64_t samples_begin = 0;
  // With buckets, after HoldResident: where each leaf's samples start in `samples` (leaves not
  // held show none); empty otherwise.
  mutable std::vector<uint64_t> resident_offset;
  // Set by the bounded-memory build (lightfield/bucketed_build.h): the samples live in files, a
  // bucket of leaves at a time.
  std::shared_ptr<SampleBuckets> buckets;
  double voxel_m = 0.0;
  size_t views = 0;

  size_t leaf_count() const { return leaf_position_m.size(); }
  uint64_t sample_count() const { return buckets ? buckets->samples() : samples.size(); }
  // Only for a leaf whose samples are in memory (all of them, or those of ForEachLeafRange's
  // current range).
  std::span<const LightFieldSample> SamplesOf(size_t leaf) const {
    if (!resident_offset.empty()) {
      return {samples.data() + resident_offset[leaf], samples.data() + resident_offset[leaf + 1]};
    }
    LUMITREE_DCHECK(leaf + 1 < leaf_offset.size() && leaf_offset[leaf] >= samples_begin &&
                    leaf_offset[leaf + 1] - samples_begin <= samples.size());
    return {samples.data() + (leaf_offset[leaf] - samples_begin),
            samples.data() + (leaf_offset[leaf + 1] - samples_begin)};
  }
  std::span<LightFieldSample> MutableSamplesOf(size_t leaf) {
    const std::span<const LightFieldSample> s = SamplesOf(leaf);
    return {samples.data() + (s.data() - samples.data()), s.size()};
  }

  // Calls fn(leaf_begin, leaf_end) for ranges of leaves that cover every leaf in order, with
  // each range's samples in memory while fn runs: one range of all leaves, or one per bucket.
  template <typename Fn>
  Status ForEachLeafRange(Fn&& fn) const {
    if (!buckets) {
      fn(size_t{0}, leaf_count());
      return Status::Ok();
    }
    resident_offset = {};
    for (size_t b = 0; b < buckets->count(); ++b) {
      if (Status s = buckets->Read(b, &samples); !s.ok()) return s;
      samples_begin = buckets->bucket(b).sample_begin;
      fn(buckets->bucket(b).leaf_begin, buckets->bucket(b).leaf_end);
    }
    samples = {};
    return Status::Ok();
  }

  // With buckets, keeps the samples of the leaves marked in `wanted` in memory together, for a
  // stage that needs them at once (the scene fit's materials and lights), until the next
  // ForEachLeafRange; fails if they are more than `max_samples`. Without buckets, nothing to do.
  Status HoldResident(const std::vector<bool>& wanted, uint64_t max_samples) const;
};

// What receives views' samples in view order (LoadTrainViews, lightfield/leaf_build.h).
using ViewSink = std::function<Status(const ViewSamples&)>;

// The samples a build holds where it is not all of them on a grid they cover: a part of a
// partition (lightfield/partition.h) holds those whose leaf `keep` accepts, on the plan's grid
// and voxel.
struct SampleSelection {
  OctreeGrid grid;
  double voxel_m = 0.0;
  std::function<bool(uint64_t leaf_key)> keep;
  // Where they come from: empty, the train views decoded; or samples stored before in the
  // order the decode keeps them (a part's, lightfield/part_samples.h), handed to the sink.
  std::function<Status(const ViewSink&)> stored;
};

// A view's samples that `selection` keeps (all of them without one, or with stored ones), in
// pixel order; `kept` is the storage for a selection's.
std::span<const LightFieldSample> SelectedSamples(const ViewSamples& v,
                                                  const std::vector<ViewCamera>& cameras,
                                                  const SampleSelection* selection,
                                                  std::vector<LightFieldSample>* kept);

// Holds every sample in memory: about 40 bytes a sample at its peak (native/README.md, "Samples").
// With a selection, the samples it keeps, on its grid and voxel.
Result<LightField> BuildLightField(const Dataset& dataset, const LightFieldOptions& options,
                                   LightFieldTimings* timings = nullptr,
                                   const SampleSelection* selection = nullptr);

// Both builds: the dataset's train pixels, an upper bound on its samples; and the one-line error
// for no samples or more than the 32-bit sort keys can hold.
uint64_t TrainPixels(const Dataset& ds);
Status CheckSampleCount(const Dataset& ds, uint64_t samples);

}  // namespace lumitree
