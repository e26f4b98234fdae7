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
  // An area light measured so is then tried as a rectangle of the disc's area: these aspects
  // (long side over short) at each of `rectangle_turns` turns of its long side in the light's
  // plane (over half a turn), then the best refined, its turn and each side on its own. A grid
  // of turns at one aspect, then of aspects at its best turn, missed the turn of a 4:1
  // rectangle by 13 degrees.
  std::vector<double> rectangle_aspects = {1.0, 1.5, 2.0, 3.0, 4.0};
  int rectangle_turns = 12;
  int rectangle_points = 32;  // about as many points on the rectangle, in near-square cells
  int rectangle_refine_rounds = 4;
  // The best rectangle counts where its long side is at least this many times its short one and
  // it lowers the cost of the square of its area by this share (see native/README.md, "Lights",
  // for what they were on a rectangle, on a disc and on the example scenes).
  double min_rectangle_aspect = 1.25;
  double min_rectangle_gain = 0.03;
};

// An area light's rectangle, where its penumbrae show one: the sides and the long side's way.
struct PenumbraRectangle {
  bool tried = false;  // the light is an area light whose disc was measured
  bool measured = false;
  double long_m = 0.0, short_m = 0.0;                   // the sides' lengths
  Eigen::Vector3f long_axis = Eigen::Vector3f::Zero();  // unit, in the light's plane
  double cost = 0.0;                                    // the linear fit's, as for the disc
  double cost_square = 0.0;  // the same, for the square of its area, turned as it is
};

struct PenumbraSize {
  bool measured = false;  // some leaf lay in a penumbra, and the best radius gained min_gain
  double radius_m = 0.0;  // a point, spot or area light's (its disc's) radius
  double cost_point = 0.0, cost_sized = 0.0;  // the linear fit's, at radius 0 and radius_m
  size_t penumbra_leaves = 0;                 // leaves whose share moved with the radius
  PenumbraRectangle rectangle;                // an area light's, tried once its disc is measured
};

// The share of light k's disc of radius `radius_m` that leaf i sees, over disc_points points
// spread over it (or, with `rim`, around its edge): the disc faces the leaf (a sphere light's
// silhouette) or lies in an area light's plane; a point the leaf's surface hides counts as
// unseen.
double DiscShareSeen(const ShadowRays& rays, const ShadingFitInput& in, size_t i,
                     const SceneLight& light, double radius_m, int disc_points, bool rim = false);

// The share of area light `light`'s rectangle, centred on it with half-sides half_long_m along
// `long_axis` and half_short_m across it in its plane, that leaf i sees, over about `points`
// points at the centres of a grid of near-square cells; a point the leaf's surface hides counts
// as unseen.
double RectangleShareSeen(const ShadowRays& rays, const ShadingFitInput& in, size_t i,
                          const SceneLight& light, const Eigen::Vector3f& long_axis,
                          double half_long_m, double half_short_m, int points);

// Light k's radius by its penumbrae on `leaves`, the other lights as their visible_lights bits
// have them. Directional lights are not measured.
PenumbraSize SizeFromPenumbrae(const ShadingFitInput& in, std::span<const size_t> leaves,
                               const ShadowRays& rays, size_t k, const ShadingFitOptions& o,
                               const PenumbraOptions& options = {});

}  // namespace lumitree
