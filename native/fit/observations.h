// What the per-leaf fits see: one observation per occupied direction-quadtree element (the thesis,
// §3.3: the quadtree elements are the supporting points), with the noise level and clipping of the
// leaf.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "appearance/background.h"
#include "lightfield/direction_quadtree.h"

namespace lumitree {

struct Observation {
  Eigen::Vector3d dir;      // unit, world: the element's mean sample direction
  Eigen::Vector2d disk;     // the same in the thesis's disk (+Z axis)
  Eigen::Vector3d rgb;      // mean colour, linear
  double weight = 1.0;      // samples in the element
  bool clipped = false;     // on a saturated plateau: the true value is at least rgb
  double brightness = 0.0;  // the thesis, §3.5: (R + G + B) / 3
};

struct LeafObservations {
  std::vector<Observation> obs;
  Eigen::Vector3d background =
      Eigen::Vector3d::Zero();  // robust estimate (appearance/background.h)
  double background_brightness = 0.0;
  // Noise of one observation's brightness: 1.4826 MAD about the background, floored (see .cc).
  double sigma = 0.0;
  double element_size = 0.0;  // edge of one quadtree element in disk units (2 / lq)
};

// `clip_level`: the sensor's, when the dataset declares one (fit/terms.h); an observation whose
// largest channel reaches it is clipped. Without it, clipping is recognised from plateaus.
LeafObservations MakeObservations(const DirectionQuadtree& quadtree, const DirectionFrame& frame,
                                  BackgroundEstimator estimator,
                                  std::optional<double> clip_level = std::nullopt);

// Fills background, brightness, clipping and sigma from `obs` (dir, disk, rgb, weight set).
// MakeObservations ends with it; synthetic tests call it directly.
void PrepareObservations(LeafObservations& leaf, BackgroundEstimator estimator,
                         std::optional<double> clip_level = std::nullopt);

}  // namespace lumitree
