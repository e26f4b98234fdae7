// Whether a light earns its place (native/README.md, "Stages"): on the samples of the views that
// the material fit and the light refinement held out (lightfield/held_out_views.h), the
// scene's prediction with the light against the same prediction without it. A light that
// explains the highlights lowers that cost; one found in a chance alignment of stray peaks, or in
// a diffuse surface's grazing-angle brightening, does not.
#pragma once

#include <span>
#include <utility>
#include <vector>

#include "scene/material_fit.h"
#include "scene/materials.h"

namespace lumitree {

// The least share of the held-out cost a light must take away to stay: any. Measured on the
// example scenes (64 and 128 px), true lights take away 3% to 68%; the one light they found
// that is not in the scene (three_lights, 64 px) added 11%.
inline constexpr double kMinLightGain = 0.0;

struct LightWorth {
  size_t samples = 0;  // held-out samples of specular leaves that see the light
  double cost_with = 0.0, cost_without = 0.0;  // their Huber cost, as the material fit's
  // The share of the cost without the light that the light takes away.
  double Gain() const { return cost_without > 0.0 ? 1.0 - cost_with / cost_without : 0.0; }
};

// The held-out samples of the specular leaves that see `light`, at most `max_samples` of them in
// an even stride: leaf and sample.
using HeldOutSample = std::pair<size_t, const LightFieldSample*>;
std::vector<HeldOutSample> HeldOutSamples(const LightField& light_field, const MaterialFitInput& in,
                                          size_t light, std::span<const SceneMaterial> materials,
                                          std::span<const uint16_t> leaf_material,
                                          size_t max_samples = 20000);

// The Huber cost of `samples` under the scene as `in` (its lights) and `materials` have it;
// `except` (an index into in.lights) left out.
double HeldOutCost(const MaterialFitInput& in, std::span<const HeldOutSample> samples,
                   std::span<const SceneMaterial> materials,
                   std::span<const uint16_t> leaf_material, double clip_level, int except = -1);

// The Huber cost of the held-out samples of `leaves` under `material` and the leaves' lights.
double MaterialHeldOutCost(const LightField& light_field, const MaterialFitInput& in,
                           std::span<const size_t> leaves, const SceneMaterial& material,
                           double clip_level);
// The same residuals' plain sum of squares, without Huber's loss: what the choice among a
// material's fitted shapes compares (scene/global_fit_stages.h, FitMaterials). Every shape meets
// the same shadow edges and stray samples, so they need no down-weighting there, and the peaks
// where the shapes differ most, which Huber's loss would count as outliers, count in full, as
// they do in an image's squared error (native/README.md, "Stages").
double MaterialHeldOutSquares(const LightField& light_field, const MaterialFitInput& in,
                              std::span<const size_t> leaves, const SceneMaterial& material,
                              double clip_level);

// `materials` and `leaf_material` as the scene fit has them; at most `max_samples` samples, in an
// even stride.
LightWorth MeasureLightWorth(const LightField& light_field, const MaterialFitInput& in,
                             size_t light, std::span<const SceneMaterial> materials,
                             std::span<const uint16_t> leaf_material, double clip_level,
                             size_t max_samples = 20000);

}  // namespace lumitree
