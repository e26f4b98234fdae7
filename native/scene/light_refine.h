// Photometric refinement of a light, with its size (README.md, "Methods", step 6).
//
// The rays of scene/light_estimate.h come from per-point peaks: a sharp highlight gives few of
// them (sharp_highlight at 256 px: 19 leaves, from a cap that spans ~7 deg seen from the light),
// so the light's depth along them is poorly fixed (9.4% position error there). Every sample of
// a specular material that sees the light also says where the highlight's edge is. This step
// fits the light's position (or direction) and its size together with the exponent and colour of
// every specular material that sees it, to those materials' samples, with the residual and Huber
// loss of the material fit (scene/specular_cost.h, LightSampleCost): a small photometric bundle
// adjustment. All of them, not only the sharp one: one small mirror sphere alone fixes the
// light's direction and angular size but hardly its distance (measured on an unseen two-sphere
// scene at 128 px: the mirror alone took the light from 3.7% to 9% error), while the broader
// lobes across the scene triangulate it. It runs for every light a specular material sees (at
// least `min_exponent` sharp), and the scene fit keeps it only where it predicts the held-out
// views better (scene/global_fit_stages.cc, JudgeOnHeldOutViews): broad lobes whose shape does
// not match the surface's can pull a light off its place, while where the rays place a light
// poorly the samples fix it (README.md, "Methods", step 6, has the measurements).
#pragma once

#include <Eigen/Geometry>
#include <span>
#include <vector>

#include "fit/solver_options.h"
#include "scene/material_fit.h"

namespace lumitree {

struct LightRefineOptions {
  double min_exponent = kMinMaterialExponent;  // every specular material (fit/bounds.h)
  size_t max_samples = 5000;
  // The position may move at most this share of the light's distance to the scene, and the
  // radius reach it: beyond, the refinement has left the basin the rays put it in.
  double max_move_share = 0.5;
  SolverOptions solver{.max_iterations = 100, .threads = 1};
  double clip_level = kNoClip;  // the sensor's, when the dataset declares one (fit/terms.h)
};

// A material that sees the light: its leaves, and its lobe as fitted so far.
struct RefineMaterial {
  std::span<const size_t> leaves;
  SceneMaterial material;
};

struct LightRefineResult {
  bool refined = false;
  SceneLight light;
  std::vector<SceneMaterial> materials;  // as `materials`, refitted with the light
  size_t samples = 0;
  double cost_before = 0.0, cost_after = 0.0;
};

// Refines in.lights[light] over the samples of every given material's leaves that see it, each
// material with its own exponent and colour, starting from the light and materials as they are.
LightRefineResult RefineLight(const LightField& lf, const MaterialFitInput& in, size_t light,
                              std::span<const RefineMaterial> materials,
                              const Eigen::AlignedBox3d& scene, const LightRefineOptions& options);

}  // namespace lumitree
