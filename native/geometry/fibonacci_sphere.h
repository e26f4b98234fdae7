// Directions spread evenly over the unit sphere: the Fibonacci (golden-angle) spiral, point i of
// n at height z = 1 - (2 i + 1) / n, turned by the golden angle from the one before. The grid
// searches over directions (scene/shading_light_search.h, scene/area_light_try.h) walk it.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace lumitree {

inline Eigen::Vector3d FibonacciSphereDirection(size_t i, size_t n) {
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / static_cast<double>(n);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = golden * static_cast<double>(i);
  return {r * std::cos(phi), r * std::sin(phi), z};
}

}  // namespace lumitree
