// A glossy material's reflected environment (native/README.md, "Stages"): a sky, or any light
// too broad to be a point or a sun, as degree-2 spherical harmonics of the direction a view
// reflects to. Each material has its own, fitted to its samples (scene/environment_fit.h), so
// its lobe's blur and its albedo are in the coefficients; the constant band is the leaves'
// backgrounds', which already hold the mean of what it adds.
#pragma once

#include <Eigen/Core>
#include <array>

#include "appearance/sh_basis.h"

namespace lumitree {

inline constexpr int kEnvironmentDegree = 2;
inline constexpr int kEnvironmentCoefficients = ShCoefficients(kEnvironmentDegree);

struct EnvironmentTerm {
  // Eigen leaves a default-constructed vector unset: zeroed here.
  EnvironmentTerm() {
    for (Eigen::Vector3f& c : sh_rgb) c.setZero();
  }
  std::array<Eigen::Vector3f, kEnvironmentCoefficients> sh_rgb;  // linear RGB per basis function
  bool present = false;
};

// The basis at the direction a view towards `to_camera` (unit) reflects to about `normal` (unit).
inline void EnvironmentWeights(const Eigen::Vector3d& normal, const Eigen::Vector3d& to_camera,
                               double* w) {
  const Eigen::Vector3d r = 2.0 * normal.dot(to_camera) * normal - to_camera;
  const double len = r.norm();
  ShBasis(kEnvironmentDegree, len > 0.0 ? Eigen::Vector3d(r / len) : normal, w);
}

inline Eigen::Vector3f ReflectedEnvironment(const EnvironmentTerm& env,
                                            const Eigen::Vector3d& normal,
                                            const Eigen::Vector3d& to_camera) {
  if (!env.present) return Eigen::Vector3f::Zero();
  double w[kEnvironmentCoefficients];
  EnvironmentWeights(normal, to_camera, w);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int k = 0; k < kEnvironmentCoefficients; ++k) sum += w[k] * env.sh_rgb[k].cast<double>();
  return sum.cast<float>();
}

}  // namespace lumitree
