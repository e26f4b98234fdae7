#include "lightfield/light_field.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include "io/exr_view.h"
#include "util/parallel.h"
#include "util/progress.h"

namespace lumitree {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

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
      out.sample.push_back({view->Rgb(p) / a, (to_cam / dist).cast<float>(),
                            static_cast<uint32_t>(frame.index)});
      out.footprint_m.push_back(static_cast<float>(depth_m / focal_px));
    }
  }
  return out;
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

Result<LightField> BuildLightField(const Dataset& ds, const LightFieldOptions& options,
                                   LightFieldTimings* timings) {
  if (Status s = options.Check(); !s.ok()) return s;
  const auto train = ds.Split("train");
  const auto t_load = std::chrono::steady_clock::now();

  // Decode and unproject the views in parallel; each worker owns whole views, so the result
  // (concatenated in view order) does not depend on scheduling.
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
  size_t total = 0;
  for (const auto& v : views) {
    if (!v.status.ok()) return v.status;
    total += v.sample.size();
  }
  if (total == 0) {
    return Status::Error(ds.root.string() + ": no surface pixels in any train view (all alpha < " +
                         std::to_string(ds.alpha_threshold) + " or depth at the sentinel)");
  }
  if (timings) timings->load_s = Seconds(t_load);
  const auto t_octree = std::chrono::steady_clock::now();

  LightField lf;
  lf.views = train.size();
  if (options.voxel_m > 0.0) {
    lf.voxel_m = options.voxel_m;
  } else {
    std::vector<float> footprints;
    footprints.reserve(total);
    for (const auto& v : views) footprints.insert(footprints.end(), v.footprint_m.begin(), v.footprint_m.end());
    auto mid = footprints.begin() + footprints.size() / 2;
    std::nth_element(footprints.begin(), mid, footprints.end());
    lf.voxel_m = options.voxel_scale * static_cast<double>(*mid);
  }
  Eigen::AlignedBox3d bounds;
  for (const auto& v : views) {
    for (const auto& p : v.point_m) bounds.extend(p.cast<double>());
  }
  auto grid = OctreeGrid::Covering(bounds, lf.voxel_m);
  if (!grid.ok()) return grid.status();

  // Key every sample, then sort by (leaf key, input order): deterministic leaves and sample order.
  struct Keyed {
    uint64_t key;
    uint64_t index;
  };
  std::vector<Keyed> keyed;
  keyed.reserve(total);
  std::vector<const ViewPoints*> owner;
  std::vector<uint64_t> view_start;
  uint64_t running = 0;
  for (const auto& v : views) {
    view_start.push_back(running);
    for (size_t k = 0; k < v.point_m.size(); ++k) {
      // Bounds cover every point, so every key exists.
      keyed.push_back({*grid->KeyOf(v.point_m[k].cast<double>()), running + k});
    }
    running += v.point_m.size();
  }
  std::sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) {
    return a.key != b.key ? a.key < b.key : a.index < b.index;
  });
  auto locate = [&](uint64_t index) -> std::pair<const ViewPoints*, size_t> {
    const size_t v = std::upper_bound(view_start.begin(), view_start.end(), index) -
                     view_start.begin() - 1;
    return {&views[v], index - view_start[v]};
  };

  std::vector<uint64_t> keys;
  lf.samples.reserve(total);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < keyed.size(); ++i) {
    if (i == 0 || keyed[i].key != keyed[i - 1].key) {
      if (i > 0) lf.leaf_position_m.push_back((sum / double(lf.samples.size() - lf.leaf_offset.back())).cast<float>());
      keys.push_back(keyed[i].key);
      lf.leaf_offset.push_back(lf.samples.size());
      sum.setZero();
    }
    auto [v, k] = locate(keyed[i].index);
    lf.samples.push_back(v->sample[k]);
    sum += v->point_m[k].cast<double>();
  }
  lf.leaf_position_m.push_back((sum / double(lf.samples.size() - lf.leaf_offset.back())).cast<float>());
  lf.leaf_offset.push_back(lf.samples.size());
  lf.octree = Octree(grid.value(), std::move(keys));
  if (timings) timings->octree_s = Seconds(t_octree);
  return lf;
}

}  // namespace lumitree
