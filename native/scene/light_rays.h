// Rays towards the lights (README.md, "Methods", step 2; the thesis's chapter 5, first proposal): a
// highlight's peak direction is the light's mirror direction about the surface normal, so
// reflecting it back about the leaf's normal points from the leaf towards the light.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <span>
#include <vector>

#include "appearance/phong_lobe.h"
#include "appearance/specular_lobe.h"  // Reflect

namespace lumitree {

struct LightRay {
  Eigen::Vector3d origin_m;  // the leaf's position
  Eigen::Vector3d dir;       // unit, towards the light
  double sigma_rad = 0.05;   // expected angular error of `dir` (see RaySigma)
  uint32_t leaf = 0;
};

// Expected angular error of a ray (radians): the lobe centre is known to a fraction of the lobe's
// half width at half maximum, acos(0.5^(1/n)) ~ sqrt(2 ln 2 / n), and the reflection doubles the
// normal's error. Sharp lobes give precise rays; broad ones (whose peak Fresnel and the
// microfacet shape also shift) give loose ones.
inline constexpr double kCentreFractionOfHalfWidth = 0.25;
inline double RaySigma(double exponent, double normal_sigma_rad) {
  const double half_width = std::acos(std::pow(0.5, 1.0 / std::max(1.0, exponent)));
  const double centre = kCentreFractionOfHalfWidth * half_width;
  return std::sqrt(centre * centre + 4.0 * normal_sigma_rad * normal_sigma_rad);
}

// Peaks at or below this cosine to the normal are not reflected: near grazing the mirror
// direction swings by twice the normal's error and more, and the lobe's centre is least certain.
inline constexpr double kMinPeakCosToNormal = 0.05;

// The share of the off-specular shift (tan(theta) / n) taken back before reflecting a peak; see
// light_rays.cc for the measurement that chose it.
inline constexpr double kOffSpecularShare = 0.5;

// One ray per fitted lobe whose centre lies on the normal's side (and whose reflection does too)
// and whose peak stands at least `min_peak` (linear radiance) above the background.
// `normal_sigma_rad`: the normals' expected error (1 deg: lightfield/leaf_normals.h's tests).
std::vector<LightRay> RaysFromLobes(std::span<const Eigen::Vector3f> leaf_position_m,
                                    std::span<const Eigen::Vector3f> leaf_normal,
                                    std::span<const std::vector<PhongLobe>> leaf_lobes,
                                    double normal_sigma_rad = M_PI / 180.0, double min_peak = 0.0);

}  // namespace lumitree
