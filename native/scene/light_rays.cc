#include "scene/light_rays.h"

#include <algorithm>

namespace lumitree {

std::vector<LightRay> RaysFromLobes(std::span<const Eigen::Vector3f> position,
                                    std::span<const Eigen::Vector3f> normal,
                                    std::span<const std::vector<PhongLobe>> lobes,
                                    double normal_sigma_rad, double min_peak) {
  std::vector<LightRay> rays;
  for (size_t i = 0; i < lobes.size(); ++i) {
    const Eigen::Vector3d n = normal[i].cast<double>();
    for (const PhongLobe& lobe : lobes[i]) {
      const Eigen::Vector3d c = lobe.centre_dir.cast<double>().normalized();
      if (!c.allFinite() || n.dot(c) <= kMinPeakCosToNormal) continue;
      if (lobe.rgb.maxCoeff() < min_peak) continue;
      // Off-specular peak: a microfacet lobe's radiance, ~ D / cos(theta_view), peaks past the
      // mirror direction, towards grazing, by about tan(theta) / n radians for a lobe of view-
      // space exponent n; shadowing-masking pulls it back part of the way. Tilt the peak back
      // towards the normal by kOffSpecularShare of that before reflecting it. Measured at 256 px
      // (light position error): share 0 gives glossy_spheres 4.5%, two_lights 11% and 14%;
      // share 1 gives 3.4%, 15% and 11% (overshoot); share 0.5 gives 1.3%, 0.9% and 4.1%.
      const double cos_t = std::clamp(n.dot(c), 1e-3, 1.0);
      const double shift = std::min(0.5, kOffSpecularShare * std::sqrt(1.0 - cos_t * cos_t) /
                                             cos_t / std::max(1.0f, lobe.exponent));
      const Eigen::Vector3d tangent = (c - cos_t * n).normalized();
      const double theta = std::acos(cos_t) - shift;
      const Eigen::Vector3d corrected =
          tangent.allFinite() ? Eigen::Vector3d(std::cos(theta) * n + std::sin(theta) * tangent)
                              : c;
      const Eigen::Vector3d l = Reflect(corrected, n).normalized();
      if (n.dot(l) <= kMinPeakCosToNormal) continue;
      rays.push_back({position[i].cast<double>(), l, RaySigma(lobe.exponent, normal_sigma_rad),
                      static_cast<uint32_t>(i)});
    }
  }
  return rays;
}

}  // namespace lumitree
