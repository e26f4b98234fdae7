// A light's size from the shadows it casts (native/README.md, "Lights"): a light of radius r at
// distance D from a floor, behind an occluder h above the floor, leaves a penumbra about
// r h / (D - h) wide, where the floor sees part of the light's disc. The highlights show a
// light's size only on a material sharp enough to mirror its disc; the diffuse shading shows it
// on any floor an object shadows. Each leaf's share of the disc is traced (shadow rays to points
// spread over it), and the radius whose shares let the linear shading fit
// (scene/shading_light_search.h) explain the backgrounds best is the light's.
#pragma once

#include <span>
#include <vector>

#include "scene/shading_light_fit.h"
#include "scene/shadow_rays.h"

namespace lumitree {

struct PenumbraOptions {
  // Points on the light's disc each leaf's share is traced to (a Vogel spiral).
  int disc_points = 12;
  // The radii tried, as angles seen from the leaves' centre (radians).
  std::vector<double> angular_radii_rad = {0.01, 0.02, 0.035, 0.055, 0.08, 0.12};
  // Then the best is refined this many times, trying a quarter of it either side, then an
  // eighth, and so on.
  int refine_rounds = 2;
  // The best radius must lower the point light's cost by this share to count. Measured at 128
  // px: 40% for area_light's softbox (an equal-area disc of 0.48 m) and sharp_highlight's 0.3 m
  // sphere; at most 9% for the 0.1 m lights of the other example scenes (two_lights' second,
  // whose best radius was then 0.2 m), whose penumbrae are narrower than a voxel.
  double min_gain = 0.2;
};

struct PenumbraSize {
  bool measured = false;  // some leaf lay in a penumbra, and the best radius gained min_gain
  double radius_m = 0.0;  // a point, spot or area light's (its disc's) radius
  double cost_point = 0.0, cost_sized = 0.0;  // the linear fit's, at radius 0 and radius_m
  size_t penumbra_leaves = 0;                 // leaves whose share moved with the radius
};

// The share of light k's disc of radius `radius_m` that leaf i sees, over disc_points points
// spread over it (or, with `rim`, around its edge): the disc faces the leaf (a sphere light's
// silhouette) or lies in an area light's plane; a point the leaf's surface hides counts as
// unseen.
double DiscShareSeen(const ShadowRays& rays, const ShadingFitInput& in, size_t i,
                     const SceneLight& light, double radius_m, int disc_points, bool rim = false);

// Light k's radius by its penumbrae on `leaves`, the other lights as their visible_lights bits
// have them. Directional lights are not measured.
PenumbraSize SizeFromPenumbrae(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadowRays& rays, size_t k, const ShadingFitOptions& o,
                               const PenumbraOptions& options = {});

}  // namespace lumitree
