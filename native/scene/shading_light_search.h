// Lights found from the diffuse shading alone (native/README.md, "Stages"), for a scene whose
// highlights show none: a matte scene is lit too, and its shading says from where.
//
// The model is ShadingCost's (scene/shading_light_fit.h): per material m and channel, a leaf's
// background is a_m0 + sum over the lights k it sees of a_mk f_k, with f_k = (n . d_k)+ / |d_k|^3
// for a point light at offset d_k and (n . l_k)+ for a directional one, every a >= 0. For fixed
// lights the a are a linear fit, made robust by reweighting (Huber), so a light is searched for
// by its cost alone:
//   1. its direction over a Fibonacci grid on the whole sphere, as a directional light, then a
//      pattern search about the best whose step halves each time;
//   2. point lights along that direction at some multiples of the leaves' radius from their
//      centre; the cheapest of these and the directional light;
//   3. a point light's position by FitLightsToShading, with shadows traced from it, until it
//      stops moving.
// A light earns its place only where it lowers the cost of leaves the search did not use (every
// second leaf) by min_held_out_gain: on a plane a directional light is a constant, on a texture
// no light explains the colours. Lights are added one at a time while each earns its place; then
// (joint_search) they are placed together and each judged against the others, and where one did
// not earn its place the search goes on from it with sets of lights searched again light by
// light, each light of a set a spot where a cone explains it better.
#pragma once

#include <functional>
#include <span>
#include <vector>

#include "scene/shading_light_fit.h"

namespace lumitree {

struct ShadingSearchOptions {
  size_t directions = 256;   // the coarse grid, about 12.7 degrees apart
  size_t pattern_steps = 8;  // then about 0.1 degrees
  // Moves at one step before it halves: where the cost is flat (a light that is not there), the
  // search would otherwise creep on.
  size_t pattern_moves = 4;
  // Point-light candidates along the direction, in the leaves' RMS radius from their centre.
  std::vector<double> distance_radii = {1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0};
  size_t max_lights = 3;
  size_t position_rounds = 4;  // FitLightsToShading moves a light at most 30% a round
  // Each round's solves stop here: a light that is not there drifts outwards, slowly.
  int placement_iterations = 20;
  // The grid and pattern searches cost each candidate on about this many of the fit's leaves,
  // in a stride; the placement with shadows, the choice between a point light and a directional
  // one, and the judgement take them all.
  size_t search_leaves = 600;
  size_t reweightings = 4;       // of the linear fit (Huber)
  size_t grid_reweightings = 1;  // on the coarse grid, which only has to find the basin
  double huber_scale = 0.02;     // as ShadingFitOptions: the linear background's residual
  // Measured at 64 and 128 px: the one light of a matte scene gains 99%, and the second tried
  // none. Searched (for the measurement only) on the example scenes whose highlights show their
  // lights, a light that is not there gained at most 22.5% (the sky of the outdoor scene), while
  // the one true light of the checker-textured scene gained 34%. Three lights over one floor
  // are not found one at a time: the first alone gains 20%.
  double min_held_out_gain = 0.3;
  // A candidate that lowers the search leaves' cost by less than this before its shadows are
  // traced is judged where it stands, unplaced. Measured at 64 and 128 px: the one light of
  // diffuse_only and of sharp_highlight lowers it by 80-94%, the second light tried by 28-35%
  // (and, placed, then lowers the held-out leaves' cost by 5-15%).
  double min_unshadowed_gain = 0.5;
  // The lights found one at a time are placed together, and those that then do not earn their
  // place against the rest (min_held_out_gain) dropped; where a light did not earn its place,
  // the search goes on adding lights up to max_lights, searching each light of a set again with
  // the others in place (research_rounds times), placing and pruning each set. The set the
  // judging leaves prefer is kept.
  bool joint_search = true;
  size_t research_rounds = 1;
  // A set of two or more lights goes on to one more only where, searched again, it lowers the
  // fit's leaves' cost by this much against the set one light smaller. Measured at 128 px: a
  // second or third light that is not there lowers it by 1-7.5% (diffuse_only, a matte spot, a
  // matte area light); the lights of matte copies of two_lights and three_lights by 16-98%.
  double min_set_gain = 0.1;
};

// Per material, the coefficients of ShadingCost's model: (1 + lights) x 3, ambient first.
struct ShadingCoefficients {
  std::vector<int> material_slot;  // per material index: its row block, or -1
  std::vector<std::vector<Eigen::Vector3d>> a;
};

// ShadingCost's falloff of one light at one leaf, before its visibility: (n . d)+ / |d|^3 times
// an area light's emitter cosine or a spot's cone share, or a directional light's (n . l)+.
double ShadingFalloff(const SceneLight& l, const Eigen::Vector3d& position_m,
                      const Eigen::Vector3d& normal);
// The robust linear fit of the coefficients to `leaves`, for fixed lights.
ShadingCoefficients FitShadingCoefficients(const ShadingFitInput& in,
                                           std::span<const size_t> leaves,
                                           const ShadingSearchOptions& options);
// Huber's cost of `leaves` under those coefficients (a leaf of a material they lack costs as if
// its prediction were 0).
double ShadingCostOf(const ShadingFitInput& in, const ShadingCoefficients& c,
                     std::span<const size_t> leaves, const ShadingSearchOptions& options);
// The screens' cost of `lights` in place of in.lights: the linear fit's, after one reweighting
// (a screen only compares), with Huber's threshold huber_scale (scene/area_light_try.h,
// spot_light_try.h).
double LinearShadingCost(const ShadingFitInput& in, std::span<const SceneLight> lights,
                         std::span<const size_t> leaves, double huber_scale);
// About `count` of `leaves`, in an even stride: what a screen costs each try on.
std::vector<size_t> LeafStride(std::span<const size_t> leaves, size_t count);

struct ShadingSearchStep {
  SceneLight light;
  double held_out_before = 0.0, held_out_after = 0.0;  // without and with it
  bool kept = false;
  double Gain() const { return held_out_before > 0.0 ? 1.0 - held_out_after / held_out_before : 0; }
};

struct ShadingSearchResult {
  std::vector<SceneLight> lights;  // those kept
  // Each light tried one at a time, the last one not kept; then each light of the set the joint
  // search keeps, against the set without it.
  std::vector<ShadingSearchStep> steps;
};

// Per leaf a bit per light, as LightVisibility gives (scene/visibility.h).
using VisibilityOf = std::function<std::vector<uint8_t>(std::span<const SceneLight>)>;

// `in.lights` and `in.visible_lights` are ignored: the search starts with none. `leaves` as
// ShadingLeaves gives them.
ShadingSearchResult FindLightsInShading(const ShadingFitInput& in, std::span<const size_t> leaves,
                                        const VisibilityOf& visibility,
                                        const ShadingFitOptions& fit,
                                        const ShadingSearchOptions& options);

}  // namespace lumitree
