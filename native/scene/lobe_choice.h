// Which lobes each material's leaves keep in `auto` (native/README.md, "Stages"): the scene's
// (the material's lobes towards the lights), the leaves' own per-point lobes, or none. The
// choice is by the Huber cost of the held-out views' samples (lightfield/held_out_views.h), the
// same cost the material fit and the light refinement minimise. A per-point lobe that explains
// a train view's edge or noise, and that a new view would see as a stray highlight, costs more
// on the views that did not shape the scene's lobes than no lobe does.
#pragma once

#include <span>
#include <vector>

#include "appearance/model.h"
#include "scene/material_fit.h"
#include "util/status.h"

namespace lumitree {

enum class LobeSource : uint8_t { kNone, kPerPoint, kScene };
const char* LobeSourceName(LobeSource source);

struct LobeChoice {
  size_t leaves = 0;
  size_t samples = 0;  // held-out samples of those leaves
  // Huber cost of those samples, compressed residuals (scene/specular_cost.h), with no lobes,
  // with the per-point lobes, and with the scene's (a specular material only).
  double cost_none = 0.0, cost_per_point = 0.0, cost_scene = 0.0;
  bool scene_specular = false;
  LobeSource chosen = LobeSource::kNone;
};

struct LobeChoiceInput {
  const MaterialFitInput& scene;
  std::span<const SceneMaterial> materials;
  std::span<const uint16_t> leaf_material;  // index, or kNoMaterialIndex
  // The per-point fit without the held-out views (FitOptions::leave_out_held_out_views): its
  // backgrounds under every source, and its lobes as the per-point ones.
  const Model& judge;
  double clip_level = kNoClip;
  int threads = 0;
};

// One choice per material, then one for the leaves in no material (the last entry). Where no
// held-out sample speaks, the choice is the one made without them: the scene's lobes for a
// specular material, else the per-point lobes. Otherwise the cheapest source wins, and a tie
// goes to the one with fewer parameters (none, then the scene's, then the per-point lobes).
Result<std::vector<LobeChoice>> ChooseLobes(const LightField& light_field,
                                            const LobeChoiceInput& in);

}  // namespace lumitree
