#include "fit/observations.h"

#include <algorithm>
#include <cmath>

#include "fit/bounds.h"

namespace lumitree {

LeafObservations MakeObservations(const DirectionQuadtree& q, const DirectionFrame& frame,
                                  BackgroundEstimator estimator, std::optional<double> clip_level) {
  LeafObservations leaf;
  leaf.element_size = 2.0 / q.edge_cells();
  leaf.obs.reserve(q.elements().size());
  for (const auto& e : q.elements()) {
    Observation o;
    o.dir = e.dir.cast<double>();
    o.disk = frame.ToDisk(o.dir);
    o.rgb = e.rgb.cast<double>();
    o.weight = e.count;
    leaf.obs.push_back(o);
  }
  PrepareObservations(leaf, estimator, clip_level);
  return leaf;
}

void PrepareObservations(LeafObservations& leaf, BackgroundEstimator estimator,
                         std::optional<double> clip_level) {
  // Every leaf prepares its observations: the scratch is kept per thread.
  thread_local std::vector<Eigen::Vector3f> colours;
  thread_local std::vector<double> dev;
  colours.clear();
  dev.clear();
  double max_channel = 0.0;
  for (const auto& o : leaf.obs) {
    colours.push_back(o.rgb.cast<float>());
    max_channel = std::max(max_channel, o.rgb.maxCoeff());
  }
  leaf.background = EstimateBackground(colours, estimator).cast<double>();
  leaf.background_brightness = leaf.background.mean();
  // Clipping (an 8-bit sensor, or a display-referred input): several observations sharing the
  // leaf's largest channel value exactly. A single maximum is just the peak.
  int at_max = 0;
  for (const auto& o : leaf.obs) at_max += o.rgb.maxCoeff() == max_channel;
  const bool has_plateau = at_max >= 2 && max_channel > 0.0;
  for (auto& o : leaf.obs) {
    o.brightness = o.rgb.mean();
    o.clipped = clip_level ? o.rgb.maxCoeff() >= *clip_level - kClipTolerance
                           : has_plateau && o.rgb.maxCoeff() == max_channel;
    dev.push_back(std::abs(o.brightness - leaf.background_brightness));
  }
  leaf.sigma = 0.0;
  if (!dev.empty()) {
    std::nth_element(dev.begin(), dev.begin() + dev.size() / 2, dev.end());
    leaf.sigma = 1.4826 * dev[dev.size() / 2];
  }
  // Floor: 0.4% of the background plus 0.001 absolute. Measured on the diffuse_only dataset (64 spp
  // Cycles, 256 px): the per-element noise there is 0.2-0.6% of the colour; a MAD of a handful of
  // elements can be near zero by chance, which would make every wiggle significant.
  leaf.sigma = std::max(leaf.sigma, 0.004 * leaf.background_brightness + 0.001);
}

}  // namespace lumitree
