#include "appearance/environment_term.h"

#include <cmath>

namespace lumitree {
namespace {

// The integral runs over s in [0, 1] with 1 - cos(theta) = s^4, dense where the lobe is: a lobe
// of exponent n is about 1/n wide in 1 - cos(theta), so at n = 1e4 a tenth of the steps lie
// within its width. Simpson's rule on this many steps.
constexpr int kSteps = 4096;

double Legendre(int l, double t) { return l == 0 ? 1.0 : l == 1 ? t : 0.5 * (3.0 * t * t - 1.0); }

}  // namespace

std::array<double, kEnvironmentDegree + 1> LobeZonalCoefficients(LobeShape shape, double exponent) {
  std::array<double, kEnvironmentDegree + 1> lambda{};
  const double normal[3] = {0.0, 0.0, 1.0};
  for (int k = 0; k <= kSteps; ++k) {
    const double s = static_cast<double>(k) / kSteps;
    const double u = s * s * s * s;  // 1 - cos(theta), theta from the normal = the mirror direction
    const double t = 1.0 - u, sin_theta = std::sqrt(std::max(0.0, u * (2.0 - u)));
    const double light[3] = {sin_theta, 0.0, t};
    const double f = SpecularFalloff(shape, normal, light, normal, exponent, 0.0);
    const double simpson = (k == 0 || k == kSteps) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    // d(solid angle) = 2 pi du, du = 4 s^3 ds.
    const double w = simpson / (3.0 * kSteps) * 2.0 * M_PI * 4.0 * s * s * s * f;
    for (int l = 0; l <= kEnvironmentDegree; ++l) lambda[l] += w * Legendre(l, t);
  }
  return lambda;
}

EnvironmentTerm PrefilteredFor(const SceneEnvironment& env, const Eigen::Vector3f& specular_rgb,
                               LobeShape shape, double exponent) {
  EnvironmentTerm term;
  if (!env.present) return term;
  const std::array<double, kEnvironmentDegree + 1> lambda = LobeZonalCoefficients(shape, exponent);
  for (int k = 0; k < kEnvironmentCoefficients; ++k) {
    term.sh_rgb[k] =
        static_cast<float>(lambda[EnvironmentBand(k)]) * specular_rgb.cwiseProduct(env.sh_rgb[k]);
  }
  term.present = true;
  return term;
}

}  // namespace lumitree
