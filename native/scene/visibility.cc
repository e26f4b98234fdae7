#include "scene/visibility.h"

#include <Eigen/Geometry>
#include <algorithm>

#include "util/parallel.h"

namespace lumitree {

std::vector<uint8_t> LightVisibility(const Octree& octree, std::span<const Eigen::Vector3f> pos,
                                     std::span<const Eigen::Vector3f> normal,
                                     std::span<const SceneLight> lights, const VisibilityOptions& o,
                                     const std::vector<bool>& wanted) {
  std::vector<uint8_t> mask(pos.size(), 0);
  Eigen::AlignedBox3d occupied;
  for (const auto& p : pos) occupied.extend(p.cast<double>());
  const double voxel = octree.grid().voxel_m();
  occupied.extend(occupied.min() - Eigen::Vector3d::Constant(voxel));
  occupied.extend(occupied.max() + Eigen::Vector3d::Constant(voxel));
  const size_t nl = std::min<size_t>(lights.size(), GlobalAppearance::kMaxLights);
  // Empty-space skipping: the Morton keys of the occupied cells 8 leaves on a side (3 levels
  // up). Inside an empty one the ray may step 4 leaves at once.
  constexpr int kCoarseShift = 9;  // 3 levels x 3 bits
  constexpr double kCoarseStepCells = 4.0;
  std::vector<uint64_t> coarse;
  coarse.reserve(octree.leaf_count());
  for (uint64_t k : octree.keys()) coarse.push_back(k >> kCoarseShift);
  coarse.erase(std::unique(coarse.begin(), coarse.end()), coarse.end());  // keys are sorted
  auto coarse_occupied = [&](const Eigen::Vector3d& x) {
    auto key = octree.grid().KeyOf(x);
    return key && std::binary_search(coarse.begin(), coarse.end(), *key >> kCoarseShift);
  };
  ParallelFor(pos.size(), o.threads, [&](size_t i) {
    if (!wanted.empty() && !wanted[i]) return;
    const Eigen::Vector3d n = normal[i].cast<double>();
    const Eigen::Vector3d p0 = pos[i].cast<double>() + o.start_offset_cells * voxel * n;
    for (size_t k = 0; k < nl; ++k) {
      const Eigen::Vector3d l = lights[k].DirectionFrom(pos[i]).cast<double>();
      if (n.dot(l) <= 0.0) continue;  // behind the surface
      // Behind an area light, or outside a spot's cone.
      if (!(lights[k].EmittedTowards(pos[i]) > 0.0f)) continue;
      if (!o.trace_shadows) {
        mask[i] |= static_cast<uint8_t>(1u << k);
        continue;
      }
      const double limit = lights[k].has_position()
                               ? (lights[k].position_m.cast<double>() - p0).norm()
                               : std::numeric_limits<double>::infinity();
      bool blocked = false;
      for (double t = 0.0; t < limit;) {
        const Eigen::Vector3d x = p0 + t * l;
        if (!occupied.contains(x)) break;
        if (!coarse_occupied(x)) {
          t += kCoarseStepCells * voxel;
          continue;
        }
        auto hit = octree.FindLeaf(x);
        if (hit && *hit != i) {
          blocked = true;
          break;
        }
        t += o.step_cells * voxel;
      }
      if (!blocked) mask[i] |= static_cast<uint8_t>(1u << k);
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
