#include "lightfield/unproject.h"

#include <cmath>

#include "io/exr_view.h"
#include "util/check.h"

namespace lumitree {

std::vector<ViewCamera> CamerasOf(const Dataset& ds) {
  std::vector<ViewCamera> cameras(ds.frames.size());
  for (const DatasetFrame& f : ds.frames) {
    const PinholeCamera& c = f.camera;
    cameras[f.index] = {c.CentreInWorld(), c.world_from_cam.linear() * -Eigen::Vector3d::UnitZ(),
                        std::sqrt(c.fl_x_px * c.fl_y_px)};
  }
  return cameras;
}

[[gnu::noinline]] Eigen::Vector3f PointOf(const LightFieldSample& s, const ViewCamera& c) {
  const Eigen::Vector3f d = s.dir_to_camera();
  const double t = s.distance_m();
  return {static_cast<float>(c.eye_m.x() - t * d.x()), static_cast<float>(c.eye_m.y() - t * d.y()),
          static_cast<float>(c.eye_m.z() - t * d.z())};
}

[[gnu::noinline]] float FootprintOf(const LightFieldSample& s, const ViewCamera& c) {
  const Eigen::Vector3f d = s.dir_to_camera();
  const double along = (double(d.x()) * c.forward.x() + double(d.y()) * c.forward.y()) +
                       double(d.z()) * c.forward.z();
  const double depth_m = -static_cast<double>(s.distance_m()) * along;
  return static_cast<float>(std::max(0.0, depth_m) / c.focal_px);
}

[[gnu::noinline]] uint64_t LeafKeyOf(const LightFieldSample& s,
                                     const std::vector<ViewCamera>& cameras,
                                     const OctreeGrid& grid) {
  const std::optional<uint64_t> key = grid.KeyOf(PointOf(s, cameras[s.view()]).cast<double>());
  LUMITREE_CHECK(key.has_value());  // the grid covers the bounds of these same points
  return *key;
}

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

}  // namespace lumitree
