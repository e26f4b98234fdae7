// A light's emitter as the penumbrae of its shadows measured it (scene/penumbra_size.h;
// native/README.md, "Lights"). The highlights shade a light with its SceneLight::radius_m, which
// takes the measured radius only where the held-out views' highlights agree; this record keeps
// what the shadows measured either way, for `info`, the PLY and the Blender import, so that the
// estimate reports a light's size and shape as the capture's truth block has them.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace lumitree {

struct PenumbraEmitter {
  // The disc's radius (an area light's: the disc of its area), metres; 0: not measured.
  float radius_m = 0.0f;
  // An area light's rectangle, where one was measured (0 and 0: none): its sides, metres, long
  // first, and the unit direction of the long side in the light's plane (world; a line, so
  // either sign).
  float long_m = 0.0f, short_m = 0.0f;
  Eigen::Vector3f long_axis = Eigen::Vector3f::Zero();

  bool measured() const { return radius_m > 0.0f; }
  bool rectangle() const { return long_m > 0.0f; }

  // What a model file may hold: nothing measured and all zero, or a finite positive radius and
  // either no rectangle or one with 0 < short <= long and a unit long axis.
  bool Valid() const {
    if (!(radius_m >= 0.0f && radius_m < 1e30f) || !long_axis.allFinite()) return false;
    if (!rectangle())
      return long_m == 0.0f && short_m == 0.0f && long_axis == Eigen::Vector3f::Zero();
    return measured() && short_m > 0.0f && short_m <= long_m && long_m < 1e30f &&
           std::abs(long_axis.norm() - 1.0f) < 1e-3f;
  }
};

}  // namespace lumitree
