// The scene's environment (appearance/environment_term.h), fitted on the residuals the scene's
// lights leave on the samples of every specular material, each reflecting it through its own lobe;
// a material keeps it only where its held-out views (lightfield/held_out_views.h) predict better
// with it (native/README.md, "Stages").
//
// A leaf's background is the median of its samples, so it already holds the mean of what the
// environment adds to them: the fit regresses each leaf's residuals about their mean, and the
// leaf's background gives up the term's mean over its samples.
#pragma once

#include <span>
#include <utility>
#include <vector>

#include "appearance/environment_term.h"
#include "scene/material_fit.h"

namespace lumitree {

struct EnvironmentFitInput {
  const MaterialFitInput& scene;
  std::span<const SceneMaterial> materials;
  std::span<const std::vector<size_t>> members;  // leaves per material
  double clip_level = kNoClip;
  int threads = 0;
};

struct MaterialEnvironment {
  EnvironmentTerm term;  // the scene's environment prefiltered for the material; present where kept
  size_t samples = 0, held_out_samples = 0;
  // The Huber cost of the held-out samples (as the material fit's), without the term and with it.
  double held_out_before = 0.0, held_out_after = 0.0;
  bool kept = false;
  // Per leaf of a kept term: what its background gives up (linear RGB).
  std::vector<std::pair<size_t, Eigen::Vector3f>> background_shift;
};

struct EnvironmentFit {
  SceneEnvironment environment;                // present where some material keeps it
  std::vector<MaterialEnvironment> materials;  // one per material; empty for one not specular
};

// Reads the samples of the specular materials' leaves (in memory, or held resident).
EnvironmentFit FitEnvironment(const LightField& light_field, const EnvironmentFitInput& in);

}  // namespace lumitree
