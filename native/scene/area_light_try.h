// Which point lights are area lights (native/README.md, "Lights"): a flat emitter, such as
// Blender's area light, sends a point at angle theta off its normal cos(theta) of its intensity
// on its axis, so a floor it lights darkens away from where it faces as well as with distance.
// A highlight cannot tell the two apart; the diffuse shading can. Each point light the shading
// placed (scene/shading_light_fit.h) is tried as an area light.
#pragma once

#include <span>

#include "scene/shading_light_fit.h"

namespace lumitree {

struct AreaLightTryOptions {
  // The screen: the emitter's normal over a Fibonacci grid of this many directions (those facing
  // the leaves' centre; 6 degrees apart), each costed by the linear fit of the coefficients on a
  // stride of about screen_leaves leaves, against the point light on the same leaves. Measured at
  // 128 px: with 128 directions (18 degrees apart) area_light's softbox cost 1.6 times the point
  // light; with 1024 it costs 0.36 of it, and the point lights of the other example scenes cost
  // 0.99 (textured_glossy's checker floor, which neither explains) to 4.0 times their point fit
  // as area lights.
  size_t directions = 1024;
  size_t screen_leaves = 600;
  // Without the screen, every point light is fitted as an area light facing the leaves' centre.
  bool screen = true;
};

// Each point light of `fit` (FitLightsToShading's result) in turn: where the screen's best area
// light (where the highlights put the light, in.lights, or where `fit` moved it) lowers the point
// light's cost by options.min_area_gain, the area light from there is
// fitted (FitLightsToShading, its position and normal free, the other lights as `fit` left
// them) and kept where its cost is that much below fit's. With options.screen off, every point
// light is fitted so, from where `fit` put it, facing the leaves' centre: the lights of the
// shading search, found with no highlight, may lie far from where a point light would (a matte
// scene under area_light's softbox: 24% of its distance off), where the screen cannot see the
// area light it is. The result's cost_before stays fit's; its cost_as_points is fit's cost_after.
ShadingFitResult TryAreaLights(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadingFitOptions& options, ShadingFitResult fit,
                               const AreaLightTryOptions& screen = {});

}  // namespace lumitree
