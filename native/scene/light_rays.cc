#include "scene/light_rays.h"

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
      const Eigen::Vector3d l = Reflect(c, n).normalized();
      if (n.dot(l) <= kMinPeakCosToNormal) continue;
      rays.push_back({position[i].cast<double>(), l, RaySigma(lobe.exponent, normal_sigma_rad),
                      static_cast<uint32_t>(i)});
    }
  }
  return rays;
}

}  // namespace lumitree
