// `--method global` and `--method auto` (README.md, "Methods"): the per-point fit first (phong for
// global, auto for auto), then what makes highlights consistent across points:
//   normals (lightfield/leaf_normals.h) -> rays from the per-point peaks (scene/light_rays.h) ->
//   lights (scene/light_estimate.h) -> materials (scene/materials.h) -> shadows
//   (scene/visibility.h) -> one lobe per material (scene/material_fit.h) -> each light's
//   position and size refined on its highlights (scene/light_refine.h), kept where the held-out
//   views say it predicts better, and then the shadows and the other materials again -> lights
//   that do not earn their place on the held-out views, and lights no specular material sees,
//   are dropped (with none left, the per-point model stands) -> for auto, each material keeps
//   the lobes that predict its held-out samples best: the scene's, its per-point ones, or none
//   (scene/lobe_choice.h).
// Without a light, the per-point model stands: global keeps the phong lobes, auto its own. It
// records the lights the diffuse shading alone shows (scene/shading_light_search.h).
#pragma once

#include <nlohmann/json.hpp>

#include "fit/fit_model.h"
#include "lightfield/leaf_normals.h"
#include "scene/environment_fit.h"
#include "scene/light_estimate.h"
#include "scene/light_refine.h"
#include "scene/lobe_choice.h"
#include "scene/material_fit.h"
#include "scene/material_join.h"
#include "scene/materials.h"
#include "scene/penumbra_size.h"
#include "scene/shading_light_fit.h"
#include "scene/shading_light_search.h"
#include "scene/visibility.h"

namespace lumitree {

struct GlobalFitOptions {
  NormalOptions normals;
  LightEstimateOptions lights;
  MaterialOptions materials;
  MaterialFitOptions material_fit;
  MaterialJoinOptions material_join;
  VisibilityOptions visibility;
  LightRefineOptions light_refine;
  ShadingFitOptions shading;
  // Where the highlights leave no light, the diffuse shading is searched for one.
  ShadingSearchOptions shading_search;
  // With a light field in buckets: at most this many samples of the glossy materials' leaves
  // held in memory at once for the material fit and the lights (LightField::HoldResident).
  uint64_t max_resident_samples = UINT64_MAX;
  // Each specular material's reflected environment (scene/environment_fit.h), where declared.
  bool fit_environment = true;
};

struct GlobalFitReport {
  double per_point_s = 0, normals_s = 0, lights_s = 0, materials_s = 0, visibility_s = 0,
         material_fit_s = 0, light_refine_s = 0, lobe_choice_s = 0;
  double shading_s = 0;  // within light_refine_s
  size_t rays = 0, normal_fallbacks = 0, materials = 0, specular_materials = 0,
         leaves_with_global_lobes = 0;
  size_t lights_dropped = 0;   // estimated, but seen by no specular material
  size_t lights_unearned = 0;  // dropped: no lower held-out cost with them (scene/light_worth.h)
  // global: lights first found from the Phong lobes' rays, none of which stayed, before the BIC
  // lobes' rays were tried; the other fields describe that second try.
  size_t lights_retried = 0;
  struct HeldOut {
    size_t light = 0;  // index before any was dropped
    size_t samples = 0;
    double gain = 0.0;
  };
  std::vector<HeldOut> held_out;
  std::vector<EstimatedLight> lights;
  struct Refinement {
    size_t light = 0;
    std::vector<size_t> materials;  // refitted with it
    size_t samples = 0;
    double cost_before = 0, cost_after = 0;
    // On the held-out views (scene/light_worth.h): the refinement stays only if it lowers this.
    double held_out_before = 0, held_out_after = 0;
    bool kept = false;
    SceneLight result;
  };
  std::vector<Refinement> refinements;  // every refinement that converged, kept or not
  // Specular materials whose lobes agreed, fitted as one (scene/material_join.h): the materials
  // by their indices before the join, and the held-out cost of their lobes and of the joined one.
  struct Join {
    std::vector<size_t> materials;
    double held_out_parts = 0, held_out_joined = 0;
    bool kept = false;
  };
  std::vector<Join> joins;
  // The lights placed by the diffuse shading (scene/shading_light_fit.h), and whether the
  // held-out views' highlights kept them.
  struct Shading {
    bool fitted = false;
    bool judged = false;  // the shading's cost fell enough to ask the held-out views
    bool kept = false;
    size_t leaves = 0;
    double cost_before = 0, cost_after = 0, held_out_before = 0, held_out_after = 0;
    double cost_as_points = 0;  // cost_after with no light made an area light
    std::vector<SceneLight> result;
    // Per light, its radius from its penumbrae where the highlights gave none
    // (scene/penumbra_size.h); empty where the shading explained too little to go on. The radii
    // measured are kept where the held-out views' highlights cost at most 2% more with them.
    std::vector<PenumbraSize> penumbrae;
    bool sizes_kept = false;
    double sized_held_out_before = 0, sized_held_out_after = 0;
    double penumbrae_s = 0;  // of the shading stage's time, the sizing and its judgement
  };
  Shading shading;
  // Lights searched for in the diffuse shading alone, where the highlights left none
  // (scene/shading_light_search.h): each one tried, and whether it earned its place.
  bool shading_searched = false;
  bool shading_lights_tried = false;  // the scene terms fitted with the lights it kept
  std::vector<ShadingSearchStep> shading_search;
  double shading_search_s = 0;
  // auto: per material, then the leaves in no material (scene/lobe_choice.h).
  std::vector<LobeChoice> lobe_choices;
  // Per material, its reflected environment's fit (scene/environment_fit.h); empty when not fitted.
  std::vector<MaterialEnvironment> environments;
  double environment_s = 0;
  nlohmann::json ToJson() const;
};

// `options.method` is kGlobal or kAuto.
Result<Model> FitGlobalModel(const LightField& light_field, const FitOptions& options,
                             const GlobalFitOptions& global, FitReport* report = nullptr,
                             GlobalFitReport* global_report = nullptr);

}  // namespace lumitree
