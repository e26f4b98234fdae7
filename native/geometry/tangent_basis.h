// An orthonormal tangent basis that is a function of the normal alone (Duff et al. 2017,
// "Building an Orthonormal Basis, Revisited"), so a surfel stores only its normal and the
// reader rebuilds the same in-plane axes as the writer.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace lumitree {

struct TangentBasis {
  Eigen::Vector3f u;  // unit, orthogonal to the normal
  Eigen::Vector3f v;  // normal x u completes a right-handed frame (u, v, normal)
};

inline TangentBasis TangentBasisOf(const Eigen::Vector3f& n) {
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z());
  const float b = n.x() * n.y() * a;
  return {Eigen::Vector3f(1.0f + sign * n.x() * n.x() * a, sign * b, -sign * n.x()),
          Eigen::Vector3f(b, sign + n.y() * n.y() * a, -n.y())};
}

}  // namespace lumitree
