// Shadows for the global model (README.md, "Methods", step 4): a light is visible from a leaf when
// the shadow ray from the leaf towards it (scene/shadow_rays.h) leaves the occupied octree
// without entering another leaf.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "appearance/global_appearance.h"
#include "lightfield/octree.h"

namespace lumitree {

struct VisibilityOptions {
  // Off where the dataset declares no shadows (fit/terms.h): every light in front of a surface
  // is visible from it, and no ray is marched.
  bool trace_shadows = true;
  double start_offset_cells = 1.5;
  double step_cells = 0.5;
  int threads = 0;
};

// Per leaf, bit k set when light k (at most GlobalAppearance::kMaxLights) is visible and in front
// of the surface. Only leaves with `wanted[i]` are traced (empty: all); the others get 0. Leaves
// of diffuse materials never show a lobe, so their rays would be wasted.
std::vector<uint8_t> LightVisibility(const Octree& octree,
                                     std::span<const Eigen::Vector3f> leaf_position_m,
                                     std::span<const Eigen::Vector3f> leaf_normal,
                                     std::span<const SceneLight> lights,
                                     const VisibilityOptions& options,
                                     const std::vector<bool>& wanted = {});

// Keeps the lights with `keep[k]` and renumbers the visibility bits to match: bit k of each mask
// moves to the kept light's new index, and the bits of dropped lights go. Returns the kept lights.
std::vector<SceneLight> KeepLights(std::span<const SceneLight> lights,
                                   const std::vector<bool>& keep, std::vector<uint8_t>* masks);

}  // namespace lumitree
