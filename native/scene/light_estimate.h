// A few lights shared by the whole scene, from the rays that the highlights point along
// (scene/light_rays.h), by robust global least squares in Ceres (README.md, "Methods", step 2).
//
// The number of lights is the data's: hypotheses come from pairs of rays (where they pass
// closest) and from single rays (a directional light makes every ray parallel). A ray agrees with
// a light when its angle to it is within `inlier_sigmas` of the ray's own expected error
// (LightRay::sigma_rad: sharp highlights give precise rays). The hypothesis most rays agree with
// is refined by Ceres over its inliers, each residual in units of its ray's sigma, with a Cauchy
// loss; its inliers and their noisy tail (three times the angle) are removed, and the search
// repeats while a light gathers at least `min_rays`. A
// refined point light further than `directional_distance` scene radii from the scene is a
// directional light, and is refitted as one. A point light inside the box of the leaves (the
// scene's own volume, where it would sit inside the objects whose highlights it makes) is a
// chance alignment and ends the search.
#pragma once

#include <Eigen/Geometry>
#include <span>
#include <vector>

#include "appearance/global_appearance.h"  // LightType
#include "fit/solver_options.h"
#include "scene/light_rays.h"

namespace lumitree {

struct EstimatedLight {
  LightType type = LightType::kPoint;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // point lights
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // directional: unit, towards the light
  size_t rays = 0;                                       // inliers
  double median_angle_deg = 0.0;                         // inliers' angle to the light

  // Unit direction from a surface point towards this light.
  Eigen::Vector3d DirectionFrom(const Eigen::Vector3d& point_m) const;
};

struct LightEstimateOptions {
  int max_lights = 4;
  double inlier_sigmas = 2.5;
  // Less support than this: no light. Support counts a precise ray (sigma 2 deg or less) as 1
  // and a vague one less, by its information (sigma ratio squared). Two rays always meet
  // somewhere; a third that agrees is the least evidence of a light (a single highlight is none).
  // Sharp highlights are seen by very few leaves (sharp_highlight at 64 views: 5), so the bar
  // cannot be higher.
  size_t min_rays = 3;
  // A further light needs at least this share of the first light's support: a second real light
  // lights a comparable part of the scene, a chance alignment of stray peaks does not.
  double min_share_of_first = 0.3;
  int hypotheses = 2048;               // ray pairs tried per light (all of them, when fewer)
  double directional_distance = 20.0;  // in scene radii
  uint32_t seed = 1;                   // deterministic
  SolverOptions solver{.max_iterations = 50, .threads = 1};  // each light's ray refinement
};

struct LightEstimate {
  std::vector<EstimatedLight> lights;
  std::vector<int>
      ray_light;  // per ray: the light whose cone (3 x the inlier bound) holds it, or -1
};

LightEstimate EstimateLights(std::span<const LightRay> rays, const Eigen::AlignedBox3d& scene,
                             const LightEstimateOptions& options);

}  // namespace lumitree
