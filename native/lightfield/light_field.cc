#include "lightfield/light_field.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "io/exr_view.h"
#include "lightfield/leaf_normals.h"
#include "lightfield/leaf_order.h"
#include "util/float_rank.h"
#include "util/parallel.h"
#include "util/progress.h"
#include "util/seconds.h"

namespace lumitree {
namespace {

// A train view's camera as the build needs it, indexed by frame: where a sample's point is
// recomputed from (its eye, the sample's direction and distance), and its pixel footprint.
struct ViewCamera {
  Eigen::Vector3d eye_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d forward = -Eigen::Vector3d::UnitZ();  // the optical axis, world frame
  double focal_px = 1.0;
};

std::vector<ViewCamera> CamerasOf(const Dataset& ds) {
  std::vector<ViewCamera> cameras(ds.frames.size());
  for (const DatasetFrame& f : ds.frames) {
    const PinholeCamera& c = f.camera;
    cameras[f.index] = {c.CentreInWorld(), c.world_from_cam.linear() * -Eigen::Vector3d::UnitZ(),
                        std::sqrt(c.fl_x_px * c.fl_y_px)};
  }
  return cameras;
}

// The world point a sample was seen at (lightfield/sample.h: before its leaf is built).
Eigen::Vector3f PointOf(const LightFieldSample& s, const ViewCamera& c) {
  return (c.eye_m - static_cast<double>(s.distance_m()) * s.dir_to_camera().cast<double>())
      .cast<float>();
}

// Planar depth over focal length: the pixel's width on the surface, metres.
float FootprintOf(const LightFieldSample& s, const ViewCamera& c) {
  const double depth_m =
      -static_cast<double>(s.distance_m()) * s.dir_to_camera().cast<double>().dot(c.forward);
  return static_cast<float>(std::max(0.0, depth_m) / c.focal_px);
}

struct ViewSamples {
  std::vector<LightFieldSample> sample;
  Eigen::AlignedBox3d bounds;  // of the samples' recomputed points
  Status status = Status::Ok();
};

ViewSamples UnprojectView(const Dataset& ds, const DatasetFrame& frame, const ViewCamera& camera) {
  ViewSamples out;
  auto view = ReadViewExr(ds.PathOf(frame), ViewReadOptions{}, frame.camera.width_px,
                          frame.camera.height_px);
  if (!view.ok()) {
    out.status = view.status();
    return out;
  }
  const PinholeCamera& cam = frame.camera;
  // Sized to the surface pixels, not the whole view: memory scales with the samples.
  size_t surface = 0;
  for (size_t p = 0; p < view->pixels(); ++p) {
    surface += IsSurfacePixel(view->alpha[p], view->depth_m[p], ds);
  }
  out.sample.reserve(surface);
  for (int j = 0; j < view->height; ++j) {
    for (int i = 0; i < view->width; ++i) {
      const size_t p = static_cast<size_t>(j) * view->width + i;
      const float depth_m = view->depth_m[p];
      if (!IsSurfacePixel(view->alpha[p], depth_m, ds)) continue;
      const Eigen::Vector3d to_cam = camera.eye_m - cam.UnprojectPixel(i, j, depth_m);
      const double dist = to_cam.norm();
      if (!(dist > 0.0)) continue;
      // Film-transparent renders store colour premultiplied by alpha; a surface pixel with
      // fractional alpha (an edge) is un-premultiplied so it carries the surface's colour.
      const float a = view->alpha[p];
      out.sample.emplace_back(view->Rgb(p) / a, (to_cam / dist).cast<float>(),
                              static_cast<uint32_t>(frame.index), static_cast<float>(dist));
      out.bounds.extend(PointOf(out.sample.back(), camera).cast<double>());
    }
  }
  return out;
}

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

// The surfel through leaf `leaf`'s points, and each sample's place on it (which replaces the
// sample's distance: lightfield/sample.h).
void FitSurfel(const std::vector<ViewCamera>& cameras, size_t leaf,
               const Eigen::Vector3f& towards_cameras, const Eigen::Vector3f& neighbourhood_normal,
               const LeafSurfaceOptions& options, std::vector<Eigen::Vector3f>* points,
               LightField* lf) {
  const uint64_t begin = lf->leaf_offset[leaf], end = lf->leaf_offset[leaf + 1];
  points->clear();
  for (uint64_t i = begin; i < end; ++i) {
    points->push_back(PointOf(lf->samples[i], cameras[lf->samples[i].view()]));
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
void FitSurfels(const std::vector<ViewCamera>& cameras,
                const std::vector<Eigen::Vector3f>& towards_cameras,
                const LightFieldOptions& options, LightField* lf) {
  NormalOptions normal_options;
  normal_options.threads = options.threads;
  lf->neighbourhood_normals =
      EstimateLeafNormals(lf->octree, lf->leaf_position_m, towards_cameras, normal_options);
  ParallelRanges(lf->leaf_count(), options.threads, [&](size_t begin, size_t end, int) {
    std::vector<Eigen::Vector3f> points;
    for (size_t leaf = begin; leaf < end; ++leaf) {
      FitSurfel(cameras, leaf, towards_cameras[leaf], lf->neighbourhood_normals.normal[leaf],
                options.surface, &points, lf);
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

// Decodes and unprojects the train views, in parallel batches appended in view order, so that
// the samples (in view order, then pixel order) do not depend on scheduling. The samples are
// appended to one array reserved for every pixel: its pages cost memory only once written.
Status LoadSamples(const Dataset& ds, const std::vector<ViewCamera>& cameras,
                   const LightFieldOptions& options, LightField* lf, Eigen::AlignedBox3d* bounds) {
  const auto train = ds.Split("train");
  if (train.empty()) return Status::Error(ds.root.string() + ": no train views");
  uint64_t pixels = 0;
  for (const DatasetFrame* f : train) pixels += uint64_t(f->camera.width_px) * f->camera.height_px;
  lf->samples.reserve(pixels);
  Progress progress("reconstruct: loading train views", train.size(), options.progress);
  // A few views per worker, so that a batch's slowest view costs little waiting.
  const size_t batch = 4 * static_cast<size_t>(ResolveThreads(options.threads));
  std::vector<ViewSamples> views;
  for (size_t first = 0; first < train.size(); first += batch) {
    views.assign(std::min(batch, train.size() - first), {});
    ParallelFor(views.size(), options.threads, [&](size_t k) {
      const DatasetFrame& frame = *train[first + k];
      views[k] = UnprojectView(ds, frame, cameras[frame.index]);
      progress.Advance();
    });
    for (const ViewSamples& v : views) {
      if (!v.status.ok()) return v.status;
      lf->samples.insert(lf->samples.end(), v.sample.begin(), v.sample.end());
      bounds->extend(v.bounds);
    }
  }
  lf->views = train.size();
  if (lf->samples.empty()) {
    return Status::Error(ds.root.string() + ": no surface pixels in any train view (all alpha < " +
                         std::to_string(ds.alpha_threshold) + " or depth at the sentinel)");
  }
  if (lf->samples.size() > std::numeric_limits<uint32_t>::max()) {
    return Status::Error(ds.root.string() + ": more than 2^32 surface samples in the train views");
  }
  return Status::Ok();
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

// Every sample keyed by its leaf, in (leaf key, view, pixel) order: deterministic leaves and
// sample order. The 12-byte keys are the only memory this needs besides the samples.
std::vector<LeafKeyed> SortByLeaf(const LightField& lf, const std::vector<ViewCamera>& cameras,
                                  const OctreeGrid& grid, int threads) {
  std::vector<LeafKeyed> keyed(lf.samples.size());
  ParallelFor(keyed.size(), threads, [&](size_t i) {
    const LightFieldSample& s = lf.samples[i];
    // Bounds cover every recomputed point, so every key exists.
    const uint64_t key = *grid.KeyOf(PointOf(s, cameras[s.view()]).cast<double>());
    keyed[i] = {static_cast<uint32_t>(key >> 32), static_cast<uint32_t>(key),
                static_cast<uint32_t>(i)};
  });
  SortLeafKeyed(&keyed, threads);
  return keyed;
}

// Leaf boundaries, the samples moved into leaf order, then the mean points and surfels
// gathered per leaf in parallel.
void BuildLeaves(const std::vector<ViewCamera>& cameras, const OctreeGrid& grid,
                 const LightFieldOptions& options, LightField* lf) {
  std::vector<uint64_t> keys;
  {
    std::vector<LeafKeyed> keyed = SortByLeaf(*lf, cameras, grid, options.threads);
    for (size_t i = 0; i < keyed.size(); ++i) {
      if (i == 0 || keyed[i].key() != keyed[i - 1].key()) {
        keys.push_back(keyed[i].key());
        lf->leaf_offset.push_back(i);
      }
    }
    lf->leaf_offset.push_back(keyed.size());
    PermuteIntoKeyOrder(&keyed, &lf->samples, options.threads);
  }
  lf->leaf_position_m.resize(keys.size());
  lf->leaf_surface.resize(keys.size());
  std::vector<Eigen::Vector3f> towards_cameras(keys.size());
  ParallelFor(keys.size(), options.threads,
              [&](size_t leaf) { GatherLeaf(cameras, leaf, lf, &towards_cameras[leaf]); });
  lf->octree = Octree(grid, std::move(keys));
  FitSurfels(cameras, towards_cameras, options, lf);
}

}  // namespace

Result<LightField> BuildLightField(const Dataset& ds, const LightFieldOptions& options,
                                   LightFieldTimings* timings) {
  if (Status s = options.Check(); !s.ok()) return s;
  const auto t_load = std::chrono::steady_clock::now();
  const std::vector<ViewCamera> cameras = CamerasOf(ds);
  LightField lf;
  Eigen::AlignedBox3d bounds;
  if (Status s = LoadSamples(ds, cameras, options, &lf, &bounds); !s.ok()) return s;
  if (timings) timings->load_s = SecondsSince(t_load);
  const auto t_octree = std::chrono::steady_clock::now();
  lf.voxel_m = VoxelSize(lf, cameras, options);
  auto grid = OctreeGrid::Covering(bounds, lf.voxel_m);
  if (!grid.ok()) return grid.status();
  BuildLeaves(cameras, grid.value(), options, &lf);
  if (timings) timings->octree_s = SecondsSince(t_octree);
  return lf;
}

}  // namespace lumitree
