// A few lights shared by the whole scene, from the rays that the highlights point along
// (scene/light_rays.h), by robust global least squares in Ceres (issue 5, deliverable 2).
//
// The number of lights is the data's: hypotheses come from pairs of rays (where they pass
// closest) and from single rays (a directional light makes every ray parallel); the one most rays
// agree with within `inlier_angle_deg` is refined by Ceres with a Cauchy loss over its inliers,
// its inliers and their noisy tail (rays within three times the angle) are removed, and the
// search repeats while a light gathers at least `min_rays`. A
// refined point light further than `directional_distance` scene radii from the scene is a
// directional light, and is refitted as one.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "appearance/global_appearance.h"  // LightType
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
  // A ray agrees with a light within this angle. Rays err by twice the normal's error plus the
  // lobe centre's: measured a few degrees (see the tests), so 6 deg.
  double inlier_angle_deg = 6.0;
  size_t min_rays = 8;          // fewer inliers than this: no light (a single highlight is none)
  int hypotheses = 512;         // ray pairs tried per light
  double directional_distance = 20.0;  // in scene radii
  uint32_t seed = 1;            // deterministic
};

struct LightEstimate {
  std::vector<EstimatedLight> lights;
  std::vector<int> ray_light;   // per ray: the light whose cone (3 x the inlier angle) holds it, or -1
};

LightEstimate EstimateLights(std::span<const LightRay> rays, const Eigen::AlignedBox3d& scene,
                             const LightEstimateOptions& options);

}  // namespace lumitree
