#include "lightfield/light_field.h"

#include <chrono>
#include <cmath>
#include <limits>

#include "lightfield/leaf_build.h"
#include "lightfield/leaf_order.h"
#include "util/check.h"
#include "util/float_rank.h"
#include "util/seconds.h"

namespace lumitree {

Status LightFieldOptions::Check() const {
  if (!(voxel_m >= 0.0) || !std::isfinite(voxel_m)) {
    return Status::Error("--voxel: expected a size in metres >= 0 (0 = automatic)");
  }
  if (!(voxel_scale > 0.0) || !std::isfinite(voxel_scale)) {
    return Status::Error("--voxel-scale: expected a positive factor");
  }
  return Status::Ok();
}

Status CheckSampleCount(const Dataset& ds, uint64_t samples) {
  if (samples == 0) {
    return Status::Error(ds.root.string() + ": no surface pixels in any train view (all alpha < " +
                         std::to_string(ds.alpha_threshold) + " or depth at the sentinel)");
  }
  if (samples > std::numeric_limits<uint32_t>::max()) {
    return Status::Error(ds.root.string() + ": more than 2^32 surface samples in the train views");
  }
  return Status::Ok();
}

Status LightField::HoldResident(const std::vector<bool>& wanted, uint64_t max_samples) const {
  if (!buckets) return Status::Ok();
  LUMITREE_CHECK(wanted.size() == leaf_count());
  uint64_t count = 0;
  for (size_t i = 0; i < leaf_count(); ++i)
    count += wanted[i] ? leaf_offset[i + 1] - leaf_offset[i] : 0;
  if (count > max_samples) {
    return Status::Error(
        "--max-memory: the scene fit needs the samples of its glossy materials "
        "in memory at once: " +
        std::to_string(count) + " samples (" +
        std::to_string((count * sizeof(LightFieldSample) >> 20) + 1) +
        " MiB), more than a quarter of the budget; give at least " +
        std::to_string((4 * count * sizeof(LightFieldSample) >> 20) + 1) +
        " MiB, or choose a per-point method such as phong");
  }
  std::vector<LightFieldSample> held;
  held.reserve(count);
  std::vector<uint64_t> offset(leaf_count() + 1, 0);
  const Status s = ForEachLeafRange([&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      offset[i] = held.size();
      if (!wanted[i]) continue;
      const std::span<const LightFieldSample> leaf = SamplesOf(i);
      held.insert(held.end(), leaf.begin(), leaf.end());
    }
  });
  if (!s.ok()) return s;
  offset[leaf_count()] = held.size();
  samples = std::move(held);
  resident_offset = std::move(offset);
  return Status::Ok();
}

uint64_t TrainPixels(const Dataset& ds) {
  uint64_t pixels = 0;
  for (const DatasetFrame* f : ds.Split("train"))
    pixels += uint64_t(f->camera.width_px) * f->camera.height_px;
  return pixels;
}

namespace {

// Every train view's samples (a selection's) appended to one array reserved for every pixel:
// its pages cost memory only once written. A selection's count is its plan's, checked when the
// plan was made.
Status LoadSamples(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                   const LightFieldOptions& options, const SampleSelection* selection,
                   LightField* lf, Eigen::AlignedBox3d* bounds) {
  lf->samples.reserve(TrainPixels(ds));
  std::vector<LightFieldSample> kept;
  const auto append = [&](const ViewSamples& v) {
    const std::span<const LightFieldSample> samples = SelectedSamples(v, cameras, selection, &kept);
    lf->samples.insert(lf->samples.end(), samples.begin(), samples.end());
    bounds->extend(v.bounds);
    return Status::Ok();
  };
  if (Status s = LoadBuildSamples(ds, cameras, options, selection, append); !s.ok()) return s;
  lf->views = ds.Split("train").size();
  return selection ? Status::Ok() : CheckSampleCount(ds, lf->samples.size());
}

// The given voxel edge, or the median pixel footprint of the train views times the scale.
double VoxelSize(const LightField& lf, const std::vector<ViewCamera>& cameras,
                 const LightFieldOptions& options) {
  if (options.voxel_m > 0.0) return options.voxel_m;
  const auto footprint = [&](size_t i) {
    const LightFieldSample& s = lf.samples[i];
    return FootprintOf(s, cameras[s.view()]);
  };
  // The sample of rank n / 2, as std::nth_element would pick, without storing the footprints.
  return options.voxel_scale *
         FloatOfRank(lf.samples.size(), lf.samples.size() / 2, footprint, options.threads);
}

}  // namespace

std::span<const LightFieldSample> SelectedSamples(const ViewSamples& v,
                                                  const std::vector<ViewCamera>& cameras,
                                                  const SampleSelection* selection,
                                                  std::vector<LightFieldSample>* kept) {
  // Stored samples are the selection's already (the plan kept them by the same cells).
  if (!selection || selection->stored) return v.sample;
  kept->clear();
  for (const LightFieldSample& x : v.sample) {
    if (selection->keep(LeafKeyOf(x, cameras, selection->grid))) kept->push_back(x);
  }
  return *kept;
}

Result<LightField> BuildLightField(const Dataset& ds, const LightFieldOptions& options,
                                   LightFieldTimings* timings, const SampleSelection* selection) {
  if (Status s = options.Check(); !s.ok()) return s;
  const auto t_load = std::chrono::steady_clock::now();
  const std::vector<ViewCamera> cameras = CamerasOf(ds);
  LightField lf;
  Eigen::AlignedBox3d bounds;
  if (Status s = LoadSamples(ds, cameras, options, selection, &lf, &bounds); !s.ok()) return s;
  if (timings) timings->load_s = SecondsSince(t_load);
  const auto t_octree = std::chrono::steady_clock::now();
  lf.voxel_m = selection ? selection->voxel_m : VoxelSize(lf, cameras, options);
  auto grid =
      selection ? Result<OctreeGrid>(selection->grid) : OctreeGrid::Covering(bounds, lf.voxel_m);
  if (!grid.ok()) return grid.status();
  BuildLeaves(cameras, grid.value(), options, &lf);
  if (timings) timings->octree_s = SecondsSince(t_octree);
  return lf;
}

}  // namespace lumitree
