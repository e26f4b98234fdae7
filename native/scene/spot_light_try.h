// Which lights are spot lights (native/README.md, "Lights"): Blender's spot light is a point
// light that shines only within a cone about its axis (appearance/spot_cone.h), so the floor it
// lights ends in a soft-rimmed ellipse and is dark beyond, where nothing shadows it. Neither a
// point nor an area light can darken a surface that faces it and sees it; the diffuse shading
// shows the cone. Each point or area light the shading placed (scene/shading_light_fit.h,
// scene/area_light_try.h) is tried as a spot light.
#pragma once

#include <span>

#include "scene/shading_light_fit.h"

namespace lumitree {

struct SpotLightTryOptions {
  // The screen guesses the cone from the leaves the light lights (those where the point fit's
  // other terms leave at least min_lit_share of what the light predicts), from where the
  // shading put the light and from where the highlights did, and costs that spot at Blender's
  // default blend by the linear fit of the coefficients on a stride of about screen_leaves
  // leaves, against the light as it is. The guess's widest lit leaf bounds the cone from above
  // where nothing else lights the floor; where other light does, leaves beyond the rim pass as
  // lit, and under a second light spot_light's 25-degree cone was guessed at 43 degrees. So the
  // half-angle is scanned from the guess plus half_angle_scan_deg down to 1 degree in steps of
  // coarse_step_deg, then by single degrees within a coarse step of the best: the cost falls
  // smoothly towards the true cone over some 10 degrees either side. A guess wider than
  // max_half_angle_deg is no spot: a point light lights everything that faces it.
  double min_lit_share = 0.5;
  double half_angle_scan_deg = 5.0;
  double coarse_step_deg = 3.0;
  double max_half_angle_deg = 80.0;
  double blend = 0.15;
  size_t screen_leaves = 600;
  // A light is fitted as a spot where the screen's best spot costs at most this share of it.
  // Measured at 128 px (64 px, 8 spp, for the first): spot_light's spot 0.50 and 0.20 of its
  // point light, a matte copy's 0.43; the point lights of the other example scenes 0.99
  // (textured_glossy's checker floor) to 10, but for the light the shading search finds on
  // diffuse_only, 0.64, whose fit then gains 3%. A grid over the axis and half-angle in its
  // place (256 directions, 5-degree steps) saw the cone only as 0.82-0.91 of the point light,
  // the true cone's cost being a cliff a degree or two wide, at ten times the cost.
  double max_screen_ratio = 0.7;
};

// Each point or area light of `fit` (FitLightsToShading's or TryAreaLights' result) in turn:
// the screen's best spot light is fitted (FitLightsToShading: its position, axis and cone free,
// the other lights as `fit` left them) where it costs at most options.max_screen_ratio of the
// light, and kept where its cost is at most (1 - o.min_area_gain) of fit's. Measured at 128 px:
// spot_light's fitted spot costs 0.17 of its point fit; where a true point light's spot was
// fitted, it gained at most 14% (glossy_spheres, with a looser screen), and diffuse_only's 3%.
// The result's cost_before and cost_as_points stay fit's.
ShadingFitResult TrySpotLights(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadingFitOptions& o, ShadingFitResult fit,
                               const SpotLightTryOptions& options = {});

}  // namespace lumitree
