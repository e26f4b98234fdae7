#include "lightfield/leaf_build.h"

#include <algorithm>

#include "lightfield/leaf_normals.h"
#include "util/allocator.h"
#include "util/parallel.h"
#include "util/progress.h"

namespace lumitree {
namespace {

// Leaf `leaf`'s mean point and the sum of its samples' directions towards the cameras.
void GatherLeaf(const std::vector<ViewCamera>& cameras, size_t leaf, LightField* lf,
                Eigen::Vector3f* towards_cameras) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  *towards_cameras = Eigen::Vector3f::Zero();
  const std::span<const LightFieldSample> samples = lf->SamplesOf(leaf);
  for (const LightFieldSample& s : samples) {
    sum += PointOf(s, cameras[s.view()]).cast<double>();
    *towards_cameras += s.dir_to_camera();
  }
  lf->leaf_position_m[leaf] = (sum / static_cast<double>(samples.size())).cast<float>();
}

// The surfel through leaf `leaf`'s points, and each sample's place on it.
void FitSurfel(const std::vector<ViewCamera>& cameras, size_t leaf,
               const Eigen::Vector3f& towards_cameras, const LeafSurfaceOptions& options,
               std::vector<Eigen::Vector3f>* points, LightField* lf) {
  const std::span<LightFieldSample> samples = lf->MutableSamplesOf(leaf);
  points->clear();
  for (const LightFieldSample& s : samples) points->push_back(PointOf(s, cameras[s.view()]));
  const Eigen::Vector3f& mean = lf->leaf_position_m[leaf];
  lf->leaf_surface[leaf] = FitLeafSurface(
      *points, mean, towards_cameras, lf->neighbourhood_normals.normal[leaf], lf->voxel_m, options);
  const TangentBasis basis = lf->leaf_surface[leaf].Basis();
  for (size_t i = 0; i < samples.size(); ++i) {
    samples[i].set_uv_m(TangentOffset(basis, mean, (*points)[i]));
  }
}

}  // namespace

Status LoadTrainViews(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                      const LightFieldOptions& options, const ViewSink& sink) {
  const auto train = ds.Split("train");
  if (train.empty()) return Status::Error(ds.root.string() + ": no train views");
  Progress progress("reconstruct: loading train views", train.size(), options.progress);
  // A few views per worker, so that a batch's slowest view costs little waiting, unless a
  // memory budget asks for fewer.
  const size_t batch = options.decode_batch_views > 0
                           ? static_cast<size_t>(options.decode_batch_views)
                           : 4 * static_cast<size_t>(ResolveThreads(options.threads));
  // Each batch is handed to the sink while the next one decodes: the sink's copy (or its write
  // to the spill) runs in order, one batch at a time, but no longer leaves the other cores idle.
  std::vector<ViewSamples> decoding, decoded;
  Status sunk = Status::Ok();
  const auto sink_batch = [&](const std::vector<ViewSamples>& views) {
    for (const ViewSamples& v : views) {
      if (!v.status.ok()) return v.status;
      if (Status s = sink(v); !s.ok()) return s;
    }
    return Status::Ok();
  };
  for (size_t first = 0; first < train.size(); first += batch) {
    decoding.assign(std::min(batch, train.size() - first), {});
    const size_t sinking = decoded.empty() ? 0 : 1;  // item 0 sinks the batch before, if any
    ParallelFor(sinking + decoding.size(), options.threads, [&](size_t k) {
      if (k < sinking) {
        sunk = sink_batch(decoded);
        return;
      }
      const DatasetFrame& frame = *train[first + k - sinking];
      decoding[k - sinking] = UnprojectView(ds, frame, cameras[frame.index]);
      progress.Advance();
    });
    if (!sunk.ok()) return sunk;
    decoded.swap(decoding);
  }
  const Status last = sink_batch(decoded);
  // Most of the batches' buffers were allocated on the workers' heaps, which nothing after the
  // decode reuses: they go back to the kernel instead of staying resident.
  ScopedFreedMemoryReturn returning;
  decoding = {};
  decoded = {};
  return last;
}

Status LoadBuildSamples(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                        const LightFieldOptions& options, const SampleSelection* selection,
                        const ViewSink& sink) {
  if (selection && selection->stored) return selection->stored(sink);
  return LoadTrainViews(ds, cameras, options, sink);
}

namespace {

// Appends the leaves of n sorted records (record i's leaf key is key_of(i)): their keys to
// `keys` and their first samples, counting from `first_sample`, to `lf->leaf_offset`.
template <typename KeyOf>
void AppendLeafStarts(size_t n, KeyOf&& key_of, uint64_t first_sample, std::vector<uint64_t>* keys,
                      LightField* lf) {
  for (size_t i = 0; i < n; ++i) {
    if (i == 0 || key_of(i) != key_of(i - 1)) {
      keys->push_back(key_of(i));
      lf->leaf_offset.push_back(first_sample + i);
    }
  }
}

void SortWideRecords(const std::vector<ViewCamera>& cameras, const OctreeGrid& grid,
                     uint64_t first_sample, int threads, std::vector<uint64_t>* keys,
                     LightField* lf) {
  std::vector<LeafKeyed> keyed(lf->samples.size());
  ParallelFor(keyed.size(), threads, [&](size_t i) {
    const uint64_t key = LeafKeyOf(lf->samples[i], cameras, grid);
    keyed[i] = {static_cast<uint32_t>(key >> 32), static_cast<uint32_t>(key),
                static_cast<uint32_t>(i)};
  });
  SortLeafKeyed(&keyed, threads);
  AppendLeafStarts(
      keyed.size(), [&](size_t i) { return keyed[i].key(); }, first_sample, keys, lf);
  PermuteIntoKeyOrder(&keyed, &lf->samples, threads);
}

void SortPackedRecords(const std::vector<ViewCamera>& cameras, const OctreeGrid& grid,
                       uint64_t first_sample, int threads, std::vector<uint64_t>* keys,
                       LightField* lf) {
  const int place_bits = PlaceBits(lf->samples.size());
  std::vector<uint64_t> words(lf->samples.size());
  ParallelFor(words.size(), threads, [&](size_t i) {
    words[i] = LeafKeyOf(lf->samples[i], cameras, grid) << place_bits | i;
  });
  SortPacked(&words, threads);
  AppendLeafStarts(
      words.size(), [&](size_t i) { return words[i] >> place_bits; }, first_sample, keys, lf);
  PermuteIntoPackedOrder(&words, place_bits, &lf->samples, threads);
}

}  // namespace

void SortIntoLeaves(const std::vector<ViewCamera>& cameras, const OctreeGrid& grid,
                    uint64_t first_sample, int threads, std::vector<uint64_t>* keys,
                    LightField* lf) {
  if (PackedRecordsFit(3 * grid.levels(), lf->samples.size())) {
    SortPackedRecords(cameras, grid, first_sample, threads, keys, lf);
  } else {
    SortWideRecords(cameras, grid, first_sample, threads, keys, lf);
  }
}

void GatherLeaves(const std::vector<ViewCamera>& cameras, size_t begin, size_t end, int threads,
                  LightField* lf, std::vector<Eigen::Vector3f>* towards_cameras) {
  ParallelFor(end - begin, threads, [&](size_t k) {
    GatherLeaf(cameras, begin + k, lf, &(*towards_cameras)[begin + k]);
  });
}

void FitSurfels(const std::vector<ViewCamera>& cameras, size_t begin, size_t end,
                const std::vector<Eigen::Vector3f>& towards_cameras,
                const LightFieldOptions& options, LightField* lf) {
  ParallelChunks(end - begin, kLeavesPerChunk, options.threads, [&](size_t b, size_t e, int) {
    std::vector<Eigen::Vector3f> points;
    for (size_t leaf = begin + b; leaf < begin + e; ++leaf) {
      FitSurfel(cameras, leaf, towards_cameras[leaf], options.surface, &points, lf);
    }
  });
}

void EstimateNeighbourhoodNormals(const std::vector<Eigen::Vector3f>& towards_cameras,
                                  const LightFieldOptions& options, LightField* lf) {
  NormalOptions normal_options;
  normal_options.threads = options.threads;
  lf->neighbourhood_normals =
      EstimateLeafNormals(lf->octree, lf->leaf_position_m, towards_cameras, normal_options);
}

void GrowSurfels(const LightFieldOptions& options, LightField* lf) {
  std::vector<Eigen::Vector4f> extent(lf->leaf_count());
  ParallelFor(lf->leaf_count(), options.threads, [&](size_t leaf) {
    extent[leaf] = ExtendTowardsNeighbours(lf->octree, lf->leaf_position_m, lf->leaf_surface, leaf,
                                           options.surface);
  });
  for (size_t leaf = 0; leaf < lf->leaf_count(); ++leaf)
    lf->leaf_surface[leaf].extent_m = extent[leaf];
}

// The leaves: boundaries, the samples moved into leaf order in place, then the mean points and
// the surfels.
void BuildLeaves(const std::vector<ViewCamera>& cameras, const OctreeGrid& grid,
                 const LightFieldOptions& options, LightField* lf) {
  std::vector<uint64_t> keys;
  SortIntoLeaves(cameras, grid, 0, options.threads, &keys, lf);
  lf->leaf_offset.push_back(lf->samples.size());
  lf->leaf_position_m.resize(keys.size());
  lf->leaf_surface.resize(keys.size());
  std::vector<Eigen::Vector3f> towards_cameras(keys.size());
  GatherLeaves(cameras, 0, keys.size(), options.threads, lf, &towards_cameras);
  lf->octree = Octree(grid, std::move(keys));
  EstimateNeighbourhoodNormals(towards_cameras, options, lf);
  FitSurfels(cameras, 0, lf->leaf_count(), towards_cameras, options, lf);
  GrowSurfels(options, lf);
  lf->leaf_towards_cameras = std::move(towards_cameras);
}

}  // namespace lumitree
