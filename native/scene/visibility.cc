#include "scene/visibility.h"

#include <Eigen/Geometry>
#include <algorithm>

#include "scene/shadow_rays.h"
#include "util/parallel.h"

namespace lumitree {

std::vector<uint8_t> LightVisibility(const Octree& octree, std::span<const Eigen::Vector3f> pos,
                                     std::span<const Eigen::Vector3f> normal,
                                     std::span<const SceneLight> lights, const VisibilityOptions& o,
                                     const std::vector<bool>& wanted) {
  std::vector<uint8_t> mask(pos.size(), 0);
  const ShadowRays rays(octree, pos, o.start_offset_cells, o.step_cells);
  const size_t nl = std::min<size_t>(lights.size(), GlobalAppearance::kMaxLights);
  ParallelFor(pos.size(), o.threads, [&](size_t i) {
    if (!wanted.empty() && !wanted[i]) return;
    const Eigen::Vector3d n = normal[i].cast<double>();
    const Eigen::Vector3d p0 = rays.StartOf(i, n);
    for (size_t k = 0; k < nl; ++k) {
      const Eigen::Vector3d l = lights[k].DirectionFrom(pos[i]).cast<double>();
      if (n.dot(l) <= 0.0) continue;  // behind the surface
      // Behind an area light, or outside a spot's cone.
      if (!(lights[k].EmittedTowards(pos[i]) > 0.0f)) continue;
      const double limit = lights[k].has_position()
                               ? (lights[k].position_m.cast<double>() - p0).norm()
                               : std::numeric_limits<double>::infinity();
      if (!o.trace_shadows || !rays.Blocked(i, p0, l, limit))
        mask[i] |= static_cast<uint8_t>(1u << k);
    }
  });
  return mask;
}

std::vector<SceneLight> KeepLights(std::span<const SceneLight> lights,
                                   const std::vector<bool>& keep, std::vector<uint8_t>* masks) {
  std::vector<SceneLight> kept;
  std::vector<int> new_index(lights.size(), -1);
  for (size_t k = 0; k < lights.size(); ++k) {
    if (!keep[k]) continue;
    new_index[k] = static_cast<int>(kept.size());
    kept.push_back(lights[k]);
  }
  for (uint8_t& mask : *masks) {
    uint8_t remapped = 0;
    for (size_t k = 0; k < lights.size(); ++k) {
      if (new_index[k] >= 0 && ((mask >> k) & 1u))
        remapped |= static_cast<uint8_t>(1u << new_index[k]);
    }
    mask = remapped;
  }
  return kept;
}

}  // namespace lumitree
