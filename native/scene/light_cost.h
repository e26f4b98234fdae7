// Residuals of the light estimate (scene/light_estimate.h): how far a light lies off a ray
// towards it, as the chord between the ray's unit direction and the unit direction from the
// ray's origin to the light. The chord is 2 sin(angle / 2): it grows monotonically up to 180
// degrees (the cross product's sine would call a light behind the ray a good fit), it does not
// depend on the light's distance (so near and far rays count alike), and it has no acos.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>
#include <cmath>

namespace lumitree {

// Below this squared distance the light sits on the ray's origin; the direction is undefined
// there and the residual is held at the ray's own (bounded) value instead of dividing by zero.
inline constexpr double kMinLightDistanceSq = 1e-18;

// Both residuals are multiplied by `weight`, 1 / the ray's expected angular error, so that a
// robust loss sees them in units of that error.

// Point light at x (3 parameters, metres, world).
struct PointLightRayCost {
  // Residuals 3; parameters: the light's position (3).
  static ceres::CostFunction* Create(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& dir,
                                     double weight) {
    return new ceres::AutoDiffCostFunction<PointLightRayCost, 3, 3>(
        new PointLightRayCost(origin_m, dir, weight));
  }

  PointLightRayCost(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& dir,
                    double weight = 1.0)
      : origin_m(origin_m), dir(dir), weight(weight) {}

  template <typename T>
  bool operator()(const T* x, T* r) const {
    using std::sqrt;
    const T d[3] = {x[0] - origin_m.x(), x[1] - origin_m.y(), x[2] - origin_m.z()};
    const T len_sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (len_sq < T(kMinLightDistanceSq)) {
      for (int k = 0; k < 3; ++k) r[k] = T(-weight * dir[k]);
      return true;
    }
    const T inv = T(1.0) / sqrt(len_sq);
    for (int k = 0; k < 3; ++k) r[k] = T(weight) * (d[k] * inv - dir[k]);
    return true;
  }

  Eigen::Vector3d origin_m, dir;
  double weight;
};

// Directional light: unit direction towards it, d (3 parameters on the unit sphere; the solver
// keeps them there with a SphereManifold).
struct DirectionalLightRayCost {
  // Residuals 3; parameters: the direction towards the light (3).
  static ceres::CostFunction* Create(const Eigen::Vector3d& dir, double weight) {
    return new ceres::AutoDiffCostFunction<DirectionalLightRayCost, 3, 3>(
        new DirectionalLightRayCost(dir, weight));
  }

  explicit DirectionalLightRayCost(const Eigen::Vector3d& dir, double weight = 1.0)
      : dir(dir), weight(weight) {}

  template <typename T>
  bool operator()(const T* d, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = T(weight) * (d[k] - dir[k]);
    return true;
  }

  Eigen::Vector3d dir;
  double weight;
};

}  // namespace lumitree
