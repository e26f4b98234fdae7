// The stages of FitGlobalModel (scene/global_fit.h), each one function over one GlobalFitState,
// in the order FitGlobalModel runs them. They are declared here so that each can be tested on
// its own (tests/native/scene/global_fit_stages_test.cc).
#pragma once

#include <functional>
#include <vector>

#include "appearance/environment_term.h"
#include "scene/global_fit.h"

namespace lumitree {

// What the stages of FitGlobalModel hand on, in the order they fill it (native/README.md,
// "Stages").
struct GlobalFitState {
  Method method = Method::kGlobal;
  Model model;                                // the per-point model; then the global one
  LeafNormals normals;                        // per leaf, world frame
  std::vector<std::vector<PhongLobe>> lobes;  // per leaf, the per-point fit's lobes
  Eigen::AlignedBox3d box;                    // the leaves' bounds, metres
  std::vector<SceneLight> lights;
  MaterialClusters clusters;
  std::vector<std::vector<size_t>> members;  // leaves per material
  std::vector<bool> candidate;               // per material: may be specular
  std::vector<bool> wanted;                  // per leaf: needs shadow rays
  std::vector<uint8_t> visible;              // per leaf, a bit per light
  std::vector<SceneMaterial> materials;
  std::vector<LobeShape> shape;            // per material, once FitMaterials has chosen it
  SceneEnvironment environment;            // the scene's, where some material keeps it
  std::vector<bool> reflects_environment;  // per material
  NormalGradients normal_gradients;        // once the materials are grouped
  // The lights the diffuse shading alone gave, where the highlights gave none.
  std::vector<SceneLight> shading_lights;

  size_t leaves() const { return model.leaf_count(); }
  MaterialFitInput MaterialInput() const {
    return {model.position_m, normals.normal,    model.background_rgb, visible, lobes,
            lights,           &normal_gradients, &model.surfels};
  }
};

// The light field's own neighbourhood normals, unless other options were asked for.
LeafNormals EstimateNormals(const LightField& lf, const FitOptions& options,
                            const GlobalFitOptions& g);
// Per-point lobes (phong for global, auto for auto), their quadtrees about the normals when
// --quadtree-axis normal asks for it.
Status FitPerPoint(const LightField& lf, const FitOptions& options, FitReport* report,
                   GlobalFitState* s);
// Lights from the rays that the per-point lobes reflect (scene/light_estimate.h).
void FindLights(const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr);
// The same from other lobes than the per-point fit's (one per leaf); they replace s->lights.
void FindLightsFrom(const GlobalFitOptions& g, std::span<const std::vector<PhongLobe>> lobes,
                    GlobalFitState* s, GlobalFitReport* gr);
// Materials by diffuse colour; those where enough leaves had a per-point lobe may be specular
// (scene/material_fit.h), and only their leaves need shadow rays. A leaf in no material that is
// brighter than the candidate material about it joins it (native/README.md, "Stages"). Then
// how each candidate leaf's normal turns across its surfel (appearance/normal_gradients.h).
void GroupMaterials(const LightField& lf, const GlobalFitOptions& g, GlobalFitState* s);
void TraceShadows(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s);
// Fits every candidate material for which `refit(m)` holds; a material that cannot be specular
// keeps its mean diffuse colour. The first call fits each with the option's shape and its
// alternatives, and keeps the one whose held-out samples' squared residuals are least
// (scene/light_worth.h, MaterialHeldOutSquares); later calls keep that shape.
void FitMaterials(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s, const std::function<bool(size_t)>& refit);
// Specular materials that touch and whose lobes agree (scene/material_join.h): each group is
// fitted as one material over all its leaves, and joined where the held-out views' cost of its
// lobe is at most max_held_out_rise above the cost of its parts' lobes. The materials are then
// numbered again in order (a joined one takes its first part's place, with that lobe), and the
// normals' gradients grouped by them again.
void JoinMaterialsByLobes(const LightField& lf, const FitOptions& options,
                          const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr);
// Each light in turn, where the sharpest material that sees it could show its disc
// (scene/light_refine.h); then shadows again (the lights moved), and every other candidate
// material again with the refined lights.
void RefineLights(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                  GlobalFitState* s, GlobalFitReport* gr);
// A light must earn its place: one whose lobes do not lower the cost of the held-out views'
// samples by kMinLightGain is dropped (scene/light_worth.h), and the materials are fitted again
// without it.
void DropUnearnedLights(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                        GlobalFitState* s, GlobalFitReport* gr);
// The point lights moved to where the diffuse shading puts them (scene/shading_light_fit.h);
// then shadows and the candidate materials again. Kept only where the held-out views'
// highlights cost no more than with the lights as they were.
void RefineLightsByShading(const LightField& lf, const FitOptions& options,
                           const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr);
// A light that no specular material sees explains no highlight: its rays were a chance
// alignment of stray peaks (Cycles noise). Drops it, and its bit from every leaf.
void DropUnseenLights(GlobalFitState* s, GlobalFitReport* gr);
// auto: each material's leaves keep the lobes that predict their held-out samples best
// (scene/lobe_choice.h). A specular material that loses to its per-point lobes or to none stops
// being specular; a leaf that keeps no per-point lobes loses them.
Status ChooseLobeSources(const LightField& lf, const FitOptions& options, const GlobalFitOptions& g,
                         GlobalFitState* s, GlobalFitReport* gr);
// Each specular material's reflected environment (scene/environment_fit.h), kept where its
// held-out views predict better with it; a kept term takes its mean over each leaf's samples out
// of the leaf's background.
Status FitEnvironmentTerms(const LightField& lf, const FitOptions& options,
                           const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr);
// No light left from the highlights: the diffuse shading of the larger materials is searched for
// lights (scene/shading_light_search.h). They light no lobe, so the images do not change; the
// model records them, and their shadows are traced only for the search's own leaves.
void FindLightsInShadingStage(const LightField& lf, const FitOptions& options,
                              const GlobalFitOptions& g, GlobalFitState* s, GlobalFitReport* gr);
// No light lights a lobe: the per-point model stands (global keeps phong's lobes, in a global
// container), with the lights the shading alone gave.
Model PerPointOnly(GlobalFitState* s);
Model AssembleGlobalModel(GlobalFitState* s, GlobalFitReport* gr);

}  // namespace lumitree
