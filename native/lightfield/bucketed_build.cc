#include "lightfield/bucketed_build.h"

#include <algorithm>
#include <chrono>

#include "lightfield/leaf_build.h"
#include "util/allocator.h"
#include "util/float_rank.h"
#include "util/progress.h"
#include "util/seconds.h"

namespace lumitree {
namespace {

constexpr size_t kChunkSamples = size_t{1} << 16;  // 1.8 MB a read
constexpr int kCoarseLevels = 6;                   // buckets are ranges of 64^3 coarse cells

Status ReadSamples(const ScratchFile& file, uint64_t first, std::vector<LightFieldSample>* out) {
  return file.Read(first * sizeof(LightFieldSample), out->data(),
                   out->size() * sizeof(LightFieldSample));
}

Status WriteSamples(const ScratchFile& file, uint64_t first,
                    std::span<const LightFieldSample> samples) {
  return file.Write(first * sizeof(LightFieldSample), samples.data(), samples.size_bytes());
}

// Every train view's samples, in view order, in a scratch file.
struct Spill {
  ScratchFile file;
  uint64_t samples = 0;
  Eigen::AlignedBox3d bounds;

  bool progress = true;

  // Calls fn(chunk) over the samples in order, a chunk at a time, with progress under `label`.
  template <typename Fn>
  Status ForEachChunk(const char* label, Fn&& fn) const {
    Progress shown(label, (samples + kChunkSamples - 1) / kChunkSamples, progress);
    std::vector<LightFieldSample> chunk;
    for (uint64_t first = 0; first < samples; first += kChunkSamples) {
      chunk.resize(std::min<uint64_t>(kChunkSamples, samples - first));
      if (Status s = ReadSamples(file, first, &chunk); !s.ok()) return s;
      fn(std::span<const LightFieldSample>(chunk));
      shown.Advance();
    }
    return Status::Ok();
  }
};

// With a selection, only the samples it keeps; their count is the plan's, checked when it was
// made, and their bounds go unused (the selection gives the grid).
Result<Spill> SpillSamples(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                           const LightFieldOptions& options, const BucketOptions& buckets,
                           const SampleSelection* selection) {
  auto file = ScratchFile::Create(buckets.scratch_folder);
  if (!file.ok()) return file.status();
  Spill spill{std::move(file.value()), 0, Eigen::AlignedBox3d(), options.progress};
  std::vector<LightFieldSample> kept;
  const auto append = [&](const ViewSamples& v) {
    const std::span<const LightFieldSample> samples = SelectedSamples(v, cameras, selection, &kept);
    const Status s = WriteSamples(spill.file, spill.samples, samples);
    spill.samples += samples.size();
    spill.bounds.extend(v.bounds);
    return s;
  };
  if (Status s = LoadBuildSamples(ds, cameras, options, selection, append); !s.ok()) return s;
  if (selection) return spill;
  if (Status s = CheckSampleCount(ds, spill.samples); !s.ok()) return s;
  return spill;
}

// As the in-memory build's: the footprint of rank n / 2, by two counting walks of the file.
Result<double> VoxelSize(const Spill& spill, const std::vector<ViewCamera>& cameras,
                         const LightFieldOptions& options) {
  if (options.voxel_m > 0.0) return options.voxel_m;
  Status status = Status::Ok();
  const auto for_each = [&](auto&& visit) {
    const Status s = spill.ForEachChunk("reconstruct: median footprint (two walks over the spill)",
                                        [&](std::span<const LightFieldSample> chunk) {
                                          for (const LightFieldSample& x : chunk)
                                            visit(0, FootprintOf(x, cameras[x.view()]));
                                        });
    if (!s.ok()) status = s;
  };
  const std::optional<float> median = FloatOfRank(spill.samples / 2, for_each, 1);
  if (!status.ok()) return status;
  LUMITREE_CHECK(median.has_value());
  return options.voxel_scale * *median;
}

// The buckets: consecutive ranges of coarse cells (Morton order), each closed before it would
// pass the sample limit; their sample ranges follow from the cells' counts.
struct BucketPlan {
  int shift = 0;                      // a key's coarse cell is key >> shift
  std::vector<uint64_t> first_cell;   // per bucket
  std::vector<SampleBucket> buckets;  // sample ranges; leaf ranges once built

  size_t BucketOf(uint64_t key) const {
    const uint64_t cell = key >> shift;
    return std::upper_bound(first_cell.begin(), first_cell.end(), cell) - first_cell.begin() - 1;
  }
};

Result<BucketPlan> PlanBuckets(const Spill& spill, const std::vector<ViewCamera>& cameras,
                               const OctreeGrid& grid, uint64_t max_samples) {
  BucketPlan plan;
  const int coarse = std::min(grid.levels(), kCoarseLevels);
  plan.shift = 3 * (grid.levels() - coarse);
  std::vector<uint64_t> count(size_t{1} << (3 * coarse), 0);
  const Status s = spill.ForEachChunk("reconstruct: planning buckets",
                                      [&](std::span<const LightFieldSample> chunk) {
                                        for (const LightFieldSample& x : chunk) {
                                          ++count[LeafKeyOf(x, cameras, grid) >> plan.shift];
                                        }
                                      });
  if (!s.ok()) return s;
  uint64_t begin = 0, in_bucket = 0;
  for (uint64_t cell = 0; cell < count.size(); ++cell) {
    if (plan.first_cell.empty() || (in_bucket > 0 && in_bucket + count[cell] > max_samples)) {
      if (!plan.buckets.empty()) plan.buckets.back().sample_end = begin;
      plan.first_cell.push_back(cell);
      plan.buckets.push_back({0, 0, begin, begin});
      in_bucket = 0;
    }
    in_bucket += count[cell];
    begin += count[cell];
  }
  plan.buckets.back().sample_end = begin;
  return plan;
}

// The samples moved from the spill into their buckets' places in a second file, keeping their
// order (view order) within each bucket; one small write buffer per bucket.
Result<ScratchFile> Distribute(const Spill& spill, const std::vector<ViewCamera>& cameras,
                               const OctreeGrid& grid, const BucketPlan& plan,
                               const BucketOptions& options) {
  auto file = ScratchFile::Create(options.scratch_folder);
  if (!file.ok()) return file.status();
  const size_t buckets = plan.buckets.size();
  // All buffers together hold at most a quarter of a bucket (or 64 samples each).
  const size_t buffer = std::clamp<uint64_t>(options.max_bucket_samples / (4 * buckets), 64, 16384);
  std::vector<std::vector<LightFieldSample>> pending(buckets);
  std::vector<uint64_t> cursor(buckets);
  for (size_t b = 0; b < buckets; ++b) cursor[b] = plan.buckets[b].sample_begin;
  Status status = Status::Ok();
  const auto flush = [&](size_t b) {
    if (status.ok()) status = WriteSamples(file.value(), cursor[b], pending[b]);
    cursor[b] += pending[b].size();
    pending[b].clear();
  };
  const Status s = spill.ForEachChunk(
      "reconstruct: distributing samples to buckets", [&](std::span<const LightFieldSample> chunk) {
        for (const LightFieldSample& x : chunk) {
          const size_t b = plan.BucketOf(LeafKeyOf(x, cameras, grid));
          pending[b].push_back(x);
          if (pending[b].size() == buffer) flush(b);
        }
      });
  for (size_t b = 0; b < buckets; ++b) flush(b);
  if (!s.ok()) return s;
  if (!status.ok()) return status;
  return std::move(file.value());
}

// Each bucket in turn: its samples sorted into leaf order (written back so), its leaves appended
// with their mean points and directions towards the cameras.
Status BuildBucketLeaves(const ScratchFile& file, const std::vector<ViewCamera>& cameras,
                         const OctreeGrid& grid, const LightFieldOptions& options, BucketPlan* plan,
                         LightField* lf, std::vector<Eigen::Vector3f>* towards_cameras) {
  std::vector<uint64_t> keys;
  Progress progress("reconstruct: sorting buckets", plan->buckets.size(), options.progress);
  for (SampleBucket& bucket : plan->buckets) {
    lf->samples.assign(bucket.size(), LightFieldSample());
    if (Status s = ReadSamples(file, bucket.sample_begin, &lf->samples); !s.ok()) return s;
    lf->samples_begin = bucket.sample_begin;
    bucket.leaf_begin = keys.size();
    SortIntoLeaves(cameras, grid, bucket.sample_begin, options.threads, &keys, lf);
    bucket.leaf_end = keys.size();
    lf->leaf_offset.push_back(bucket.sample_end);  // the last leaf's end, until the next bucket
    lf->leaf_position_m.resize(keys.size());
    towards_cameras->resize(keys.size());
    GatherLeaves(cameras, bucket.leaf_begin, bucket.leaf_end, options.threads, lf, towards_cameras);
    lf->leaf_offset.pop_back();
    if (Status s = WriteSamples(file, bucket.sample_begin, lf->samples); !s.ok()) return s;
    progress.Advance();
  }
  lf->leaf_offset.push_back(plan->buckets.back().sample_end);
  lf->samples = {};
  lf->octree = Octree(grid, std::move(keys));
  return Status::Ok();
}

// Each bucket in turn: its leaves' surfels, and the samples' offsets on them.
Status FitBucketSurfels(const std::vector<ViewCamera>& cameras,
                        const std::vector<Eigen::Vector3f>& towards_cameras,
                        const LightFieldOptions& options, LightField* lf) {
  lf->leaf_surface.resize(lf->leaf_count());
  for (size_t b = 0; b < lf->buckets->count(); ++b) {
    const SampleBucket& bucket = lf->buckets->bucket(b);
    if (Status s = lf->buckets->Read(b, &lf->samples); !s.ok()) return s;
    lf->samples_begin = bucket.sample_begin;
    FitSurfels(cameras, bucket.leaf_begin, bucket.leaf_end, towards_cameras, options, lf);
    if (Status s = lf->buckets->Write(b, lf->samples); !s.ok()) return s;
  }
  lf->samples = {};
  return Status::Ok();
}

// The samples of every train view in their buckets, and what the buckets were planned from.
struct Bucketed {
  ScratchFile file;
  OctreeGrid grid;
  BucketPlan plan;
  double voxel_m = 0.0;
};

// Decode into the spill, then plan and distribute; the spill's file is closed (and its disk
// space given back) on return. A selection fixes the grid and voxel.
Result<Bucketed> SpillAndDistribute(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                                    const LightFieldOptions& options,
                                    const BucketOptions& bucket_options,
                                    const SampleSelection* selection, LightFieldTimings* timings) {
  const auto t_load = std::chrono::steady_clock::now();
  LightFieldOptions decoding = options;
  decoding.decode_batch_views = bucket_options.decode_batch_views;
  auto spill = SpillSamples(ds, cameras, decoding, bucket_options, selection);
  if (!spill.ok()) return spill.status();
  if (timings) timings->load_s = SecondsSince(t_load);
  auto voxel =
      selection ? Result<double>(selection->voxel_m) : VoxelSize(spill.value(), cameras, options);
  if (!voxel.ok()) return voxel.status();
  auto grid = selection ? Result<OctreeGrid>(selection->grid)
                        : OctreeGrid::Covering(spill->bounds, voxel.value());
  if (!grid.ok()) return grid.status();
  auto plan = PlanBuckets(spill.value(), cameras, grid.value(), bucket_options.max_bucket_samples);
  if (!plan.ok()) return plan.status();
  auto file = Distribute(spill.value(), cameras, grid.value(), plan.value(), bucket_options);
  if (!file.ok()) return file.status();
  return Bucketed{std::move(file.value()), grid.value(), std::move(plan.value()), voxel.value()};
}

}  // namespace

Result<LightField> BuildLightFieldInBuckets(const Dataset& ds, const LightFieldOptions& options,
                                            const BucketOptions& bucket_options,
                                            LightFieldTimings* timings,
                                            const SampleSelection* selection) {
  if (Status s = options.Check(); !s.ok()) return s;
  LUMITREE_CHECK(bucket_options.max_bucket_samples > 0);
  const auto t_start = std::chrono::steady_clock::now();
  const std::vector<ViewCamera> cameras = CamerasOf(ds);
  auto bucketed = SpillAndDistribute(ds, cameras, options, bucket_options, selection, timings);
  if (!bucketed.ok()) return bucketed.status();
  // Decoding is done, and its buffers, reused from view to view, are freed; from here on the
  // budget counts what stays allocated.
  ReturnFreedMemory();
  Bucketed& b = bucketed.value();
  LightField lf;
  lf.views = ds.Split("train").size();
  lf.voxel_m = b.voxel_m;
  std::vector<Eigen::Vector3f> towards_cameras;
  if (Status s =
          BuildBucketLeaves(b.file, cameras, b.grid, options, &b.plan, &lf, &towards_cameras);
      !s.ok()) {
    return s;
  }
  lf.buckets = std::make_shared<SampleBuckets>(std::move(b.file), std::move(b.plan.buckets));
  EstimateNeighbourhoodNormals(towards_cameras, options, &lf);
  if (Status s = FitBucketSurfels(cameras, towards_cameras, options, &lf); !s.ok()) return s;
  GrowSurfels(options, &lf);
  lf.leaf_towards_cameras = std::move(towards_cameras);
  if (timings) timings->octree_s = SecondsSince(t_start) - timings->load_s;
  return lf;
}

}  // namespace lumitree
