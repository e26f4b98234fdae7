// The Phong specular lobe of the thesis (§3.3, eq. 3.9): colour * cos^n(theta_p), theta_p the angle
// between the viewing direction (towards the camera) and the lobe's centre direction (the mirror
// direction of the light). Templated so the fit (Ceres Jets) and the renderer evaluate the very
// same expression.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace lumitree {

// Below this cosine the lobe is taken as 0. cos^n there is at most 1e-12 (n >= 1), so the step is
// invisible, and log() never sees a denormal or zero.
inline constexpr double kMinLobeCos = 1e-12;

// cos^n evaluated as exp(n log c) in the working precision (native/README.md, "Numerics"): pow() of
// a Jet with a base near 0 and a huge exponent under/overflows its derivative, exp/log do not. No
// acos, no sqrt: the cosine comes from a dot product of unit vectors.
template <typename T>
T PhongFalloff(const T& cos_angle, const T& exponent) {
  if (cos_angle <= T(kMinLobeCos)) return T(0.0);
  using std::exp;
  using std::log;
  return exp(exponent * log(cos_angle));
}

struct PhongLobe {
  Eigen::Vector3f centre_dir = Eigen::Vector3f::UnitZ();  // unit, world frame
  Eigen::Vector3f rgb = Eigen::Vector3f::Zero();          // peak colour above the background
  float exponent = 1.0f;                                  // n >= 1

  Eigen::Vector3f Radiance(const Eigen::Vector3d& dir_to_camera) const {
    const double c = centre_dir.cast<double>().dot(dir_to_camera);
    return rgb * static_cast<float>(PhongFalloff(c, static_cast<double>(exponent)));
  }
};

}  // namespace lumitree
