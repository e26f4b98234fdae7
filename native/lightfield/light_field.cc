#include "lightfield/light_field.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#include "io/exr_view.h"
#include "lightfield/leaf_normals.h"
#include "util/parallel.h"
#include "util/progress.h"
#include "util/seconds.h"

namespace lumitree {
namespace {

struct ViewPoints {
  std::vector<Eigen::Vector3f> point_m;
  std::vector<LightFieldSample> sample;
  std::vector<float> footprint_m;  // depth / focal length: the pixel's width on the surface
  Status status = Status::Ok();
};

ViewPoints UnprojectView(const Dataset& ds, const DatasetFrame& frame) {
  ViewPoints out;
  auto view = ReadViewExr(ds.PathOf(frame), ViewReadOptions{}, frame.camera.width_px,
                          frame.camera.height_px);
  if (!view.ok()) {
    out.status = view.status();
    return out;
  }
  const PinholeCamera& cam = frame.camera;
  const Eigen::Vector3d eye = cam.CentreInWorld();
  const double focal_px = std::sqrt(cam.fl_x_px * cam.fl_y_px);
  // Sized to the surface pixels, not the whole view: memory scales with the samples.
  size_t surface = 0;
  for (size_t p = 0; p < view->pixels(); ++p) {
    surface += IsSurfacePixel(view->alpha[p], view->depth_m[p], ds);
  }
  out.point_m.reserve(surface);
  out.sample.reserve(surface);
  out.footprint_m.reserve(surface);
  for (int j = 0; j < view->height; ++j) {
    for (int i = 0; i < view->width; ++i) {
      const size_t p = static_cast<size_t>(j) * view->width + i;
      const float depth_m = view->depth_m[p];
      if (!IsSurfacePixel(view->alpha[p], depth_m, ds)) continue;
      const Eigen::Vector3d x = cam.UnprojectPixel(i, j, depth_m);
      Eigen::Vector3d to_cam = eye - x;
      const double dist = to_cam.norm();
      if (!(dist > 0.0)) continue;
      // Film-transparent renders store colour premultiplied by alpha; a surface pixel with
      // fractional alpha (an edge) is un-premultiplied so it carries the surface's colour.
      const float a = view->alpha[p];
      out.point_m.push_back(x.cast<float>());
      out.sample.emplace_back(view->Rgb(p) / a, (to_cam / dist).cast<float>(),
                              static_cast<uint32_t>(frame.index));
      out.footprint_m.push_back(static_cast<float>(depth_m / focal_px));
    }
  }
  return out;
}

// A sample's place in the sort: its leaf key, in two halves so that the record packs into 12
// bytes, and its place in the views' samples taken one after another (ViewRuns).
struct Keyed {
  uint32_t key_hi, key_lo, place;
  uint64_t key() const { return uint64_t{key_hi} << 32 | key_lo; }
};
static_assert(sizeof(Keyed) == 12);

// Where each view's samples start among all of them, and back from a place to (view, index).
struct ViewRuns {
  std::vector<uint64_t> start;  // views + 1 entries
  std::pair<uint32_t, uint32_t> Locate(uint32_t place) const {
    const auto v = std::upper_bound(start.begin(), start.end(), place) - start.begin() - 1;
    return {static_cast<uint32_t>(v), static_cast<uint32_t>(place - start[v])};
  }
};

// Leaf `leaf` (samples [begin, end) of the sorted order): its samples in order, the mean of
// their points, and the sum of their directions towards the cameras.
void GatherLeaf(const std::vector<ViewPoints>& views, const ViewRuns& runs,
                const std::vector<Keyed>& keyed, size_t leaf, LightField* lf,
                Eigen::Vector3f* towards_cameras) {
  const uint64_t begin = lf->leaf_offset[leaf], end = lf->leaf_offset[leaf + 1];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  *towards_cameras = Eigen::Vector3f::Zero();
  for (uint64_t i = begin; i < end; ++i) {
    const auto [view, k] = runs.Locate(keyed[i].place);
    const ViewPoints& v = views[view];
    lf->samples[i] = v.sample[k];
    sum += v.point_m[k].cast<double>();
    *towards_cameras += lf->samples[i].dir_to_camera();
  }
  lf->leaf_position_m[leaf] = (sum / static_cast<double>(end - begin)).cast<float>();
}

// The surfel through leaf `leaf`'s points, and each sample's place on it.
void FitSurfel(const std::vector<ViewPoints>& views, const ViewRuns& runs,
               const std::vector<Keyed>& keyed, size_t leaf, const Eigen::Vector3f& towards_cameras,
               const Eigen::Vector3f& neighbourhood_normal, const LeafSurfaceOptions& options,
               std::vector<Eigen::Vector3f>* points, LightField* lf) {
  const uint64_t begin = lf->leaf_offset[leaf], end = lf->leaf_offset[leaf + 1];
  points->clear();
  for (uint64_t i = begin; i < end; ++i) {
    const auto [view, k] = runs.Locate(keyed[i].place);
    points->push_back(views[view].point_m[k]);
  }
  const Eigen::Vector3f& mean = lf->leaf_position_m[leaf];
  lf->leaf_surface[leaf] =
      FitLeafSurface(*points, mean, towards_cameras, neighbourhood_normal, lf->voxel_m, options);
  const TangentBasis basis = lf->leaf_surface[leaf].Basis();
  for (uint64_t i = begin; i < end; ++i) {
    lf->samples[i].set_uv_m(TangentOffset(basis, mean, (*points)[i - begin]));
  }
}

// Every leaf's surfel, once the octree exists: the neighbourhood normals they fall back on, each
// leaf's own plane and rectangle, then the rectangles grown towards their neighbours (from the
// fitted surfels of all leaves, so the growth does not depend on the order of the leaves).
void FitSurfels(const std::vector<ViewPoints>& views, const ViewRuns& runs,
                const std::vector<Keyed>& keyed,
                const std::vector<Eigen::Vector3f>& towards_cameras,
                const LightFieldOptions& options, LightField* lf) {
  NormalOptions normal_options;
  normal_options.threads = options.threads;
  lf->neighbourhood_normals =
      EstimateLeafNormals(lf->octree, lf->leaf_position_m, towards_cameras, normal_options);
  ParallelRanges(lf->leaf_count(), options.threads, [&](size_t begin, size_t end, int) {
    std::vector<Eigen::Vector3f> points;
    for (size_t leaf = begin; leaf < end; ++leaf) {
      FitSurfel(views, runs, keyed, leaf, towards_cameras[leaf],
                lf->neighbourhood_normals.normal[leaf], options.surface, &points, lf);
    }
  });
  std::vector<Eigen::Vector4f> extent(lf->leaf_count());
  ParallelFor(lf->leaf_count(), options.threads, [&](size_t leaf) {
    extent[leaf] = ExtendTowardsNeighbours(lf->octree, lf->leaf_position_m, lf->leaf_surface, leaf,
                                           options.surface);
  });
  for (size_t leaf = 0; leaf < lf->leaf_count(); ++leaf)
    lf->leaf_surface[leaf].extent_m = extent[leaf];
}

}  // namespace

Status LightFieldOptions::Check() const {
  if (!(voxel_m >= 0.0) || !std::isfinite(voxel_m)) {
    return Status::Error("--voxel: expected a size in metres >= 0 (0 = automatic)");
  }
  if (!(voxel_scale > 0.0) || !std::isfinite(voxel_scale)) {
    return Status::Error("--voxel-scale: expected a positive factor");
  }
  return Status::Ok();
}

namespace {

// Decodes and unprojects the train views in parallel; each worker owns whole views, so the
// result (in view order) does not depend on scheduling.
Result<std::vector<ViewPoints>> LoadViews(const Dataset& ds, const LightFieldOptions& options,
                                          size_t* total) {
  const auto train = ds.Split("train");
  if (train.empty()) return Status::Error(ds.root.string() + ": no train views");
  std::vector<ViewPoints> views(train.size());
  {
    Progress progress("reconstruct: loading train views", train.size(), options.progress);
    std::atomic<bool> failed{false};
    ParallelFor(train.size(), options.threads, [&](size_t v) {
      if (failed) return;
      views[v] = UnprojectView(ds, *train[v]);
      if (!views[v].status.ok()) failed = true;
      progress.Advance();
    });
  }
  *total = 0;
  for (const auto& v : views) {
    if (!v.status.ok()) return v.status;
    *total += v.sample.size();
  }
  if (*total == 0) {
    return Status::Error(ds.root.string() + ": no surface pixels in any train view (all alpha < " +
                         std::to_string(ds.alpha_threshold) + " or depth at the sentinel)");
  }
  if (*total > std::numeric_limits<uint32_t>::max()) {
    return Status::Error(ds.root.string() + ": more than 2^32 surface samples in the train views");
  }
  return views;
}

// The given voxel edge, or the median pixel footprint of the train views times the scale. The
// footprints are not needed again: each view's are freed as they are gathered.
double VoxelSize(std::vector<ViewPoints>* views, size_t total, const LightFieldOptions& options) {
  const bool automatic = !(options.voxel_m > 0.0);
  std::vector<float> footprints;
  if (automatic) footprints.reserve(total);
  for (auto& v : *views) {
    if (automatic) footprints.insert(footprints.end(), v.footprint_m.begin(), v.footprint_m.end());
    v.footprint_m = {};
  }
  if (!automatic) return options.voxel_m;
  auto mid = footprints.begin() + footprints.size() / 2;
  std::nth_element(footprints.begin(), mid, footprints.end());
  return options.voxel_scale * static_cast<double>(*mid);
}

ViewRuns RunsOf(const std::vector<ViewPoints>& views) {
  ViewRuns runs{std::vector<uint64_t>(views.size() + 1, 0)};
  for (size_t v = 0; v < views.size(); ++v) {
    runs.start[v + 1] = runs.start[v] + views[v].point_m.size();
  }
  return runs;
}

// Every sample keyed by its leaf and ordered by (leaf key, view, pixel): deterministic leaves and
// sample order. Each view is keyed and sorted on its own (in parallel), then the sorted views are
// merged pairwise, lower views first; std::merge is stable, so ties keep view order. Runs live
// side by side in one buffer and merge into a second one, round by round: two allocations in all,
// which matters at millions of samples (page faults dominated otherwise).
std::vector<Keyed> SortByLeaf(const std::vector<ViewPoints>& views, const ViewRuns& runs,
                              const OctreeGrid& grid, int threads) {
  const auto by_key = [](const Keyed& a, const Keyed& b) {
    return a.key_hi != b.key_hi ? a.key_hi < b.key_hi : a.key_lo < b.key_lo;
  };
  const size_t total = runs.start.back();
  std::vector<uint64_t> run_start = runs.start;
  std::vector<Keyed> keyed(total), scratch(total);
  ParallelFor(views.size(), threads, [&](size_t v) {
    Keyed* run = keyed.data() + run_start[v];
    for (size_t k = 0; k < views[v].point_m.size(); ++k) {
      // Bounds cover every point, so every key exists.
      const uint64_t key = *grid.KeyOf(views[v].point_m[k].cast<double>());
      run[k] = {static_cast<uint32_t>(key >> 32), static_cast<uint32_t>(key),
                static_cast<uint32_t>(run_start[v] + k)};
    }
    std::stable_sort(run, run + views[v].point_m.size(), by_key);
  });
  while (run_start.size() > 2) {
    const size_t count = run_start.size() - 1;
    std::vector<uint64_t> next_start;
    for (size_t r = 0; r < count; r += 2) next_start.push_back(run_start[r]);
    next_start.push_back(total);
    ParallelFor((count + 1) / 2, threads, [&](size_t m) {
      const uint64_t a0 = run_start[2 * m], a1 = run_start[2 * m + 1];
      const uint64_t b1 = 2 * m + 2 <= count ? run_start[2 * m + 2] : a1;
      std::merge(keyed.begin() + a0, keyed.begin() + a1, keyed.begin() + a1, keyed.begin() + b1,
                 scratch.begin() + a0, by_key);
    });
    keyed.swap(scratch);
    run_start.swap(next_start);
  }
  return keyed;
}

// Leaf boundaries, then the samples, mean points and surfels gathered per leaf in parallel. Once
// gathered, the views' own samples are freed (the heap reuses them); their points serve the
// surfels.
void BuildLeaves(std::vector<ViewPoints>* views, const ViewRuns& runs,
                 const std::vector<Keyed>& keyed, const OctreeGrid& grid,
                 const LightFieldOptions& options, LightField* lf) {
  std::vector<uint64_t> keys;
  for (size_t i = 0; i < keyed.size(); ++i) {
    if (i == 0 || keyed[i].key() != keyed[i - 1].key()) {
      keys.push_back(keyed[i].key());
      lf->leaf_offset.push_back(i);
    }
  }
  lf->leaf_offset.push_back(keyed.size());
  lf->samples.resize(keyed.size());
  lf->leaf_position_m.resize(keys.size());
  lf->leaf_surface.resize(keys.size());
  std::vector<Eigen::Vector3f> towards_cameras(keys.size());
  ParallelFor(keys.size(), options.threads, [&](size_t leaf) {
    GatherLeaf(*views, runs, keyed, leaf, lf, &towards_cameras[leaf]);
  });
  for (ViewPoints& v : *views) v.sample = {};
  lf->octree = Octree(grid, std::move(keys));
  FitSurfels(*views, runs, keyed, towards_cameras, options, lf);
}

}  // namespace

Result<LightField> BuildLightField(const Dataset& ds, const LightFieldOptions& options,
                                   LightFieldTimings* timings) {
  if (Status s = options.Check(); !s.ok()) return s;
  const auto t_load = std::chrono::steady_clock::now();
  size_t total = 0;
  auto views = LoadViews(ds, options, &total);
  if (!views.ok()) return views.status();
  if (timings) timings->load_s = SecondsSince(t_load);
  const auto t_octree = std::chrono::steady_clock::now();
  LightField lf;
  lf.views = views->size();
  lf.voxel_m = VoxelSize(&views.value(), total, options);
  Eigen::AlignedBox3d bounds;
  for (const auto& v : views.value()) {
    for (const auto& p : v.point_m) bounds.extend(p.cast<double>());
  }
  auto grid = OctreeGrid::Covering(bounds, lf.voxel_m);
  if (!grid.ok()) return grid.status();
  const ViewRuns runs = RunsOf(views.value());
  {
    const std::vector<Keyed> keyed = SortByLeaf(views.value(), runs, grid.value(), options.threads);
    BuildLeaves(&views.value(), runs, keyed, grid.value(), options, &lf);
  }
  if (timings) timings->octree_s = SecondsSince(t_octree);
  return lf;
}

}  // namespace lumitree
