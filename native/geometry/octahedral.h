// Unit vectors in 4 bytes: the octahedral mapping (Cigolle et al. 2014, "A Survey of Efficient
// Representations for Independent Unit Vectors") quantised to two int16. The largest angular
// error is about 0.005 degrees, far below the normals' own error.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

namespace lumitree {

inline float SignNotZero(float x) { return x >= 0.0f ? 1.0f : -1.0f; }

inline Eigen::Matrix<int16_t, 2, 1> EncodeOctahedral(const Eigen::Vector3f& v) {
  const float l1 = std::abs(v.x()) + std::abs(v.y()) + std::abs(v.z());
  Eigen::Vector2f p = l1 > 0.0f ? Eigen::Vector2f(v.x() / l1, v.y() / l1) : Eigen::Vector2f(0, 0);
  if (v.z() < 0.0f) {  // fold the lower hemisphere over the diagonals
    p = Eigen::Vector2f((1.0f - std::abs(p.y())) * SignNotZero(p.x()),
                        (1.0f - std::abs(p.x())) * SignNotZero(p.y()));
  }
  auto q = [](float x) {
    return static_cast<int16_t>(std::lround(std::clamp(x, -1.0f, 1.0f) * 32767.0f));
  };
  return {q(p.x()), q(p.y())};
}

inline Eigen::Vector3f DecodeOctahedral(const Eigen::Matrix<int16_t, 2, 1>& e) {
  const float x = e.x() / 32767.0f, y = e.y() / 32767.0f;
  Eigen::Vector3f v(x, y, 1.0f - std::abs(x) - std::abs(y));
  if (v.z() < 0.0f) {
    const float ox = v.x();
    v.x() = (1.0f - std::abs(v.y())) * SignNotZero(ox);
    v.y() = (1.0f - std::abs(ox)) * SignNotZero(v.y());
  }
  return v.normalized();
}

}  // namespace lumitree
