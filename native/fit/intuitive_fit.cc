#include "fit/intuitive_fit.h"

#include <algorithm>
#include <limits>

#include "fit/phong_fit.h"

namespace lumitree {

std::optional<IntuitiveHighlight> FitIntuitiveLeaf(const LeafObservations& leaf) {
  if (leaf.obs.empty()) return std::nullopt;
  const auto peak =
      std::max_element(leaf.obs.begin(), leaf.obs.end(),
                       [](const auto& a, const auto& b) { return a.brightness < b.brightness; });
  if (peak->brightness <= leaf.background_brightness + kPeakSigmas * leaf.sigma)
    return std::nullopt;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Vector3d colour = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& o : leaf.obs) {
    if (o.brightness < peak->brightness - leaf.sigma) continue;
    lo = lo.cwiseMin(o.disk);
    hi = hi.cwiseMax(o.disk);
    centre += o.disk;
    colour += o.rgb;
    ++count;
  }
  centre /= count;
  colour = (colour / count - leaf.background).cwiseMax(0.0);
  IntuitiveHighlight h;
  h.centre_disk = centre.cast<float>();
  h.rgb = colour.cast<float>();
  h.plateau_radius = static_cast<float>(((hi.x() - lo.x()) + (hi.y() - lo.y())) / 4.0);  // eq. 3.8
  double nearest_bg = std::numeric_limits<double>::infinity(), farthest = 0.0;
  for (const auto& o : leaf.obs) {
    const double d = (o.disk - centre).norm();
    farthest = std::max(farthest, d);
    if (std::abs(o.brightness - leaf.background_brightness) <= 2.0 * leaf.sigma) {
      nearest_bg = std::min(nearest_bg, d);
    }
  }
  // No element at the background: the highlight covers every observed direction.
  const double radius = std::isfinite(nearest_bg) ? nearest_bg : farthest + leaf.element_size;
  h.highlight_radius = static_cast<float>(std::max(radius, h.plateau_radius + leaf.element_size));
  return h;
}

}  // namespace lumitree
