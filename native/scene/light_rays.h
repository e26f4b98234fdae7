// Rays towards the lights (issue 5, deliverable 2; the seed's chapter 5, first proposal): a
// highlight's peak direction is the light's mirror direction about the surface normal, so
// reflecting it back about the leaf's normal points from the leaf towards the light.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "appearance/phong_lobe.h"

namespace lumitree {

struct LightRay {
  Eigen::Vector3d origin_m;  // the leaf's position
  Eigen::Vector3d dir;       // unit, towards the light
  uint32_t leaf = 0;
};

// Peaks at or below this cosine to the normal are not reflected: near grazing the mirror
// direction swings by twice the normal's error and more, and the lobe's centre is least certain.
inline constexpr double kMinPeakCosToNormal = 0.05;

// The mirror direction of unit `v` about unit normal `n` (pbrt's Reflect): 2 (n.v) n - v.
inline Eigen::Vector3d Reflect(const Eigen::Vector3d& v, const Eigen::Vector3d& n) {
  return 2.0 * n.dot(v) * n - v;
}

// One ray per fitted lobe whose centre lies on the normal's side (and whose reflection does too).
std::vector<LightRay> RaysFromLobes(std::span<const Eigen::Vector3f> leaf_position_m,
                                    std::span<const Eigen::Vector3f> leaf_normal,
                                    std::span<const std::vector<PhongLobe>> leaf_lobes);

}  // namespace lumitree
