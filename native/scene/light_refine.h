// Photometric refinement of a light, with its size (issue 5, deliverable 2 taken further).
//
// The rays of scene/light_estimate.h come from per-point peaks: a sharp highlight gives few of
// them (sharp_highlight at 256 px: 19 leaves, from a cap that spans ~7 deg seen from the light),
// so the light's depth along them is poorly fixed (9.4% position error there). Every sample of
// the sharpest material that sees the light also says where the highlight's edge is. This step
// fits the light's position (or direction) and its size together with that material's exponent
// and colour to those samples, with the residual and Huber loss of the material fit
// (scene/specular_cost.h, LightSampleCost): a small photometric bundle adjustment. It runs only
// where some specular material is at least `min_exponent` sharp: a broad lobe convolved with a
// small disc looks like a slightly broader lobe, so it fixes neither the size nor the position
// better than the rays did, and the scene does not call for it.
#pragma once

#include <span>

#include <Eigen/Geometry>

#include "scene/material_fit.h"

namespace lumitree {

struct LightRefineOptions {
  double min_exponent = 300.0;   // Phong half-width 3.9 deg and less
  size_t max_samples = 5000;
  int max_iterations = 100;
  // The position may move at most this share of the light's distance to the scene, and the
  // radius reach it: beyond, the refinement has left the basin the rays put it in.
  double max_move_share = 0.5;
  int threads = 1;
};

struct LightRefineResult {
  bool refined = false;
  SceneLight light;
  SceneMaterial material;
  size_t samples = 0;
  double cost_before = 0.0, cost_after = 0.0;
};

// Refines in.lights[light] over the samples of the material's `leaves` (those that see it),
// starting from the light and the material as they are.
LightRefineResult RefineLight(const LightField& lf, const MaterialFitInput& in, size_t light,
                              std::span<const size_t> leaves, const SceneMaterial& material,
                              const Eigen::AlignedBox3d& scene, const LightRefineOptions& options);

}  // namespace lumitree
