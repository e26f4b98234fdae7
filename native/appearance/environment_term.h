// The reflected environment (native/README.md, "Stages"): a sky, or any light too broad to be a
// point or a sun. The scene has one, its radiance by direction as degree-2 spherical harmonics
// (SceneEnvironment); each glossy material that keeps it reflects it through its own lobe, which
// blurs it (EnvironmentTerm, the environment prefiltered for the material: PrefilteredFor). The
// constant band is the leaves' backgrounds', which already hold the mean of what it adds.
#pragma once

#include <Eigen/Core>
#include <array>

#include "appearance/sh_basis.h"
#include "appearance/specular_lobe.h"

namespace lumitree {

inline constexpr int kEnvironmentDegree = 2;
inline constexpr int kEnvironmentCoefficients = ShCoefficients(kEnvironmentDegree);

// The band (degree) of each basis function: 0, 1 1 1, 2 2 2 2 2.
inline constexpr int EnvironmentBand(int k) { return k < 1 ? 0 : k < 4 ? 1 : 2; }

// The scene's environment: the radiance it sends in from each direction, as harmonics of that
// direction (world axes), in the unit of the lights' strength: a material's specular colour is
// its highlight's peak under one light, so a material of that colour facing a uniform sky of
// radiance 1 reflects the colour times its lobe's solid angle.
struct SceneEnvironment {
  SceneEnvironment() {
    for (Eigen::Vector3f& c : sh_rgb) c.setZero();
  }
  std::array<Eigen::Vector3f, kEnvironmentCoefficients> sh_rgb;  // linear RGB per basis function
  bool present = false;
};

// What one material reflects of it: harmonics of the direction a view reflects to.
struct EnvironmentTerm {
  // Eigen leaves a default-constructed vector unset: zeroed here.
  EnvironmentTerm() {
    for (Eigen::Vector3f& c : sh_rgb) c.setZero();
  }
  std::array<Eigen::Vector3f, kEnvironmentCoefficients> sh_rgb;  // linear RGB per basis function
  bool present = false;
};

// The lobe's zonal coefficients by band (the Funk-Hecke theorem): a lobe f about the mirror
// direction r turns the harmonic Y_lm of the incoming direction into Lambda_l Y_lm(r), with
// Lambda_l = 2 pi integral of f(t) P_l(t) over t = cos(angle from r), P_l the Legendre
// polynomial. Lambda_0 is the lobe's solid angle (2 pi / (n + 1) for Phong's cos^n). Taken
// numerically from the lobe itself (SpecularFalloff, a point light, the view along the normal,
// where each shape is a lobe about r), so every shape gets its own.
std::array<double, kEnvironmentDegree + 1> LobeZonalCoefficients(LobeShape shape, double exponent);

// The environment as a material of that lobe and specular colour reflects it.
EnvironmentTerm PrefilteredFor(const SceneEnvironment& env, const Eigen::Vector3f& specular_rgb,
                               LobeShape shape, double exponent);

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
