// Point lights placed by the diffuse shading they cast (native/README.md, "Stages").
//
// A highlight fixes a light's direction well and its distance poorly: on one convex object the
// highlight's place changes little as the light moves along its ray. The shading it casts on the
// scene's diffuse surfaces changes a great deal: a Lambertian leaf lit by a point light at
// offset d is albedo x power x (n . d) / |d|^3, so over a floor the brightness falls off with
// the cube of the distance and turns with the angle. Each leaf's background (the diffuse part of
// its samples) is fitted as, per material m and channel, a_m0 + sum over the lights k it sees
// (shadow rays) of a_mk (n . d_k)+ / |d_k|^3 for a point light or a_mk (n . l_k)+ for a
// directional one, with a_mk >= 0 the material's albedo times light k's power and a_m0 the
// light from everywhere else; the point lights' positions and every a are fitted jointly by
// nonlinear least squares (Ceres, Huber loss), from the lights the highlights gave. The scene
// fit keeps the moved lights only where the held-out views' highlights agree
// (scene/global_fit_stages.cc, RefineLightsByShading).
#pragma once

#include <ceres/dynamic_autodiff_cost_function.h>

#include <span>
#include <vector>

#include "appearance/global_appearance.h"
#include "fit/solver_options.h"

namespace lumitree {

struct ShadingFitOptions {
  size_t min_material_leaves = 500;  // smaller materials say little about the falloff
  size_t max_leaves = 5000;          // in an even stride over the materials' leaves
  // A point light may move at most this share of its distance to the leaves' centre.
  double max_move_share = 0.3;
  // Huber's threshold on the linear background residual: a leaf further off is a texture, a
  // shadow edge or inter-reflected light, not the falloff.
  double huber_scale = 0.02;
  // Each of the fit's two solves (the coefficients alone, then everything) stops here. Measured
  // at 128²: at most 34 iterations on the scenes where the shading places the lights; on the
  // checker-textured floor, which it cannot explain, the second solve crawled on to 100 (3.3 s
  // of a 3.5 s stage) for a 1.4% lower cost, well short of min_cost_drop.
  SolverOptions solver{
      .max_iterations = 50, .threads = 1, .linear_solver = ceres::SPARSE_NORMAL_CHOLESKY};
  // The scene fit keeps the moved lights where the shading's cost falls by at least this share
  // (measured at 128²: 8-72% where the shading placed the lights within 2.3% of their distance,
  // 0.3% on a checker-textured floor, which it cannot explain) and the held-out views'
  // highlights cost at most this share more: a highlight hardly says how far its light is, only
  // where it lies. Measured with GGX and Phong lobes: -6% to +0.7% on those scenes, +9.4% on
  // the textured one. The microfacet lobe fits the highlights closer, so the same move is a
  // larger share of a smaller cost: +2.0% for three_lights (128², auto), +2.3% for area_light
  // and +3.3% for spot_light (64², 8 spp), each a move to within 2.8% of the true lights and to
  // their true types, which 2% turned down; still turned down: +6.9% on glossy_spheres (64²).
  double min_cost_drop = 0.05;
  double max_held_out_rise = 0.04;
  // The lights' radii from their penumbrae (scene/penumbra_size.h) stay where the held-out
  // highlights cost at most this share more with them (measured: +3.7% for area_light's
  // softbox at 128², whose highlights do not take its size).
  double max_sized_held_out_rise = 0.02;
  // A point light becomes an area light (a flat emitter) where that lowers the point fit's cost
  // by at least this share. Measured at 128²: 67% on area_light's tilted softbox; at most 13.6%
  // for a true point light (sharp_highlight's, whose floor the area fit bends a little closer),
  // and below 10% on the other example scenes.
  double min_area_gain = 0.3;
};

struct ShadingFitInput {
  std::span<const Eigen::Vector3f> position_m, normal, background_rgb;
  std::span<const uint16_t> leaf_material;  // index, or kNoMaterialIndex
  std::span<const uint8_t> visible_lights;  // per leaf, a bit per light, for the leaves used
  std::span<const SceneLight> lights;
  // Optional, for the linear fit alone (FitShadingCoefficients, ShadingCostOf): per leaf and
  // light (leaf-major) the share of the light's disc the leaf sees (scene/penumbra_size.h), in
  // place of visible_lights' bits.
  std::span<const float> visible_share = {};
};

struct ShadingFitResult {
  bool fitted = false;
  std::vector<SceneLight> lights;  // lights moved; area lights turned, spot lights' cones fitted
  size_t leaves = 0;
  double cost_before = 0.0, cost_after = 0.0;  // with the starting lights' best coefficients
  double cost_as_points = 0.0;  // TryAreaLights: cost_after before any light became an area
};

// The leaves the fit uses: those of materials with at least min_material_leaves leaves, at most
// max_leaves of them in an even stride, in leaf order.
std::vector<size_t> ShadingLeaves(std::span<const uint16_t> leaf_material, size_t materials,
                                  const ShadingFitOptions& options);

// The mean position of `leaves` (the origin for none): how far a light is, and where an area
// light is first turned to face.
Eigen::Vector3d LeavesCentre(const ShadingFitInput& in, std::span<const size_t> leaves);

// Fits in.lights' point- and area-light positions, and the area lights' normals, to the
// backgrounds of `leaves`.
ShadingFitResult FitLightsToShading(const ShadingFitInput& in, std::span<const size_t> leaves,
                                    const ShadingFitOptions& options);

// The shading fit again from `lights` (one of fit.lights turned into another type), adopted in
// place of *fit where its cost is at most (1 - o.min_area_gain) of fit's; *fit keeps its
// cost_before and cost_as_points. Whether it was adopted.
bool RefitIfCheaper(const ShadingFitInput& in, std::span<const size_t> leaves,
                    const ShadingFitOptions& o, std::vector<SceneLight> lights,
                    ShadingFitResult* fit);

// One leaf's residual, linear RGB: the shading model minus the background. Parameter blocks: the
// leaf's material's coefficients (3 x (1 + lights): ambient first, then per light), then one
// position (3) per point, area or spot light, then one unit normal (3) per area light, whose
// emitter's cosine towards the leaf, (-m . d)+ / |d|, scales its falloff, then one unit axis (3)
// per spot light and last its cone (2: the cosine of its half-angle, its blend), whose share
// (appearance/spot_cone.h) scales its falloff. Directional lights enter through their fixed
// cosines.
struct ShadingCost {
  Eigen::Vector3d position_m, normal, background_rgb;
  std::vector<int> point_light;      // per light: index among the point and area lights, or -1
  std::vector<int> area_light;       // per light: index among the area lights, or -1
  std::vector<int> spot_light;       // per light: index among the spot lights, or -1
  std::vector<double> fixed_cosine;  // per light: (n . l)+ of a directional light, else 0
  std::vector<bool> visible;         // per light
  // How many lights have a position, an area light's normal, a spot's axis (Create counts them).
  int located_lights = 0, area_lights = 0, spot_lights = 0;

  template <typename T>
  bool operator()(T const* const* p, T* residual) const;
  // The cost function for Ceres, with its parameter block sizes.
  static ceres::CostFunction* Create(ShadingCost cost);
};

}  // namespace lumitree
