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
  // The screen: the spot's axis over a Fibonacci grid of this many directions (about 12.7
  // degrees apart) within max_axis_off_aim_deg of the way from the light to the leaves'
  // centre, and for each the cone's half-angle from 5 to 85 degrees in steps of
  // half_angle_step_deg, at Blender's default blend; each costed by the linear fit of the
  // coefficients on a stride of about screen_leaves leaves, against the light as it is, where
  // the shading put it and where the highlights did.
  size_t directions = 256;
  double max_axis_off_aim_deg = 60.0;
  double half_angle_step_deg = 5.0;
  double blend = 0.15;
  size_t screen_leaves = 600;
  // A light is fitted as a spot where the screen's best spot costs at most this share of it.
  // The screen sees a cone only roughly: the linear cost falls steeply within a degree or two
  // of the true cone's axis and edge, which the grid rarely lands on (spot_light's 25-degree
  // cone: the grid's best is 35-40 degrees and costs 0.82-0.85 of the point light; the fit from
  // there finds 25.3-26.1 degrees at 0.17-0.43 of the cost). Measured at 128 px on the other
  // example scenes: their lights cost 0.997 (textured_glossy's checker floor) to 3.6 times as
  // spots; a softer blend in the screen (0.5, 1) gave no sharper separation.
  double max_screen_ratio = 0.95;
};

// Each point or area light of `fit` (FitLightsToShading's or TryAreaLights' result) in turn:
// the screen's best spot light is fitted (FitLightsToShading: its position, axis and cone free,
// the other lights as `fit` left them) where it costs at most options.max_screen_ratio of the
// light, and kept where its cost is at most (1 - o.min_area_gain) of fit's. Measured at 128 px:
// spot_light's fitted spot costs 0.17 of its point fit; where a true point light's spot was
// fitted, it gained at most 14% (glossy_spheres, with a soft screen). The result's cost_before
// and cost_as_points stay fit's.
ShadingFitResult TrySpotLights(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadingFitOptions& o, ShadingFitResult fit,
                               const SpotLightTryOptions& options = {});

}  // namespace lumitree
