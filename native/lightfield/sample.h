// One light-field sample (the thesis, §2.3), stored in 28 bytes (native/README.md, "Samples"):
// there is one per surface pixel of every train view, so the sample is what reconstruction's
// memory scales with.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace lumitree {

// The colour a train view saw at a surface point, the unit direction from that point towards the
// camera (world frame), the view, and where on the leaf's surfel the point lies.
//  - Colour: three floats. Half floats were tried and are not enough: rounding to 11 bits makes
//    over half of a quiet leaf's samples equal, and the robust background (its median and MAD,
//    appearance/background.h) then sees no spread at all; `sharp_highlight` lost its light.
//  - Direction: octahedral, 31 bits per axis (Cigolle et al. 2014, "A Survey of Efficient
//    Representations for Independent Unit Vectors"): as exact as a float vector, in two thirds
//    of its bytes. 16 bits per axis (4.3e-5 rad) were tried and are not enough: the fit of a
//    near-mirror's light (`sharp_highlight`, exponent ~10^5) went elsewhere.
//  - View: the frame's index, 32 bits.
//  - Surfel offset: two half floats, metres (11 significant bits of a fraction of a voxel).
class LightFieldSample {
 public:
  LightFieldSample() = default;
  LightFieldSample(const Eigen::Vector3f& rgb, const Eigen::Vector3f& dir_to_camera,
                   uint32_t view) {
    rgb_ = rgb;
    EncodeDirection(dir_to_camera);
    view_ = view;
  }

  const Eigen::Vector3f& rgb() const { return rgb_; }
  // Unit length.
  Eigen::Vector3f dir_to_camera() const { return Decode(oct_[0], oct_[1]); }
  uint32_t view() const { return view_; }
  // Where on the leaf's surfel the sample was seen: its offset from the leaf's mean point in the
  // leaf's tangent basis (lightfield/leaf_surface.h), metres. Zero until the leaf is built.
  Eigen::Vector2f uv_m() const {
    return {static_cast<float>(uv_m_[0]), static_cast<float>(uv_m_[1])};
  }
  void set_uv_m(const Eigen::Vector2f& uv_m) {
    uv_m_[0] = Eigen::half(uv_m.x());
    uv_m_[1] = Eigen::half(uv_m.y());
  }

 private:
  static constexpr double kOctSteps = 2147483647.0;

  static Eigen::Vector3f Decode(int32_t a, int32_t b) {
    const double x = a / kOctSteps, y = b / kOctSteps;
    Eigen::Vector3d d(x, y, 1.0 - std::abs(x) - std::abs(y));
    if (d.z() < 0.0) {
      d.x() = (1.0 - std::abs(y)) * std::copysign(1.0, x);
      d.y() = (1.0 - std::abs(x)) * std::copysign(1.0, y);
    }
    return d.normalized().cast<float>();
  }

  // The direction folded onto the octahedron |x| + |y| + |z| = 1, flattened to [-1, 1]^2, and
  // rounded to the 31-bit grid.
  void EncodeDirection(const Eigen::Vector3f& dir) {
    const Eigen::Vector3d d = dir.cast<double>();
    const double l1 = std::abs(d.x()) + std::abs(d.y()) + std::abs(d.z());
    Eigen::Vector2d p(d.x() / l1, d.y() / l1);
    if (d.z() < 0.0) {
      p = Eigen::Vector2d((1.0 - std::abs(p.y())) * std::copysign(1.0, p.x()),
                          (1.0 - std::abs(p.x())) * std::copysign(1.0, p.y()));
    }
    for (int a = 0; a < 2; ++a) {
      oct_[a] = static_cast<int32_t>(std::lround(std::clamp(p[a], -1.0, 1.0) * kOctSteps));
    }
  }

  Eigen::Vector3f rgb_ = Eigen::Vector3f::Zero();
  int32_t oct_[2] = {0, 0};
  uint32_t view_ = 0;
  Eigen::half uv_m_[2] = {Eigen::half(0.0f), Eigen::half(0.0f)};
};

static_assert(sizeof(LightFieldSample) == 28);

}  // namespace lumitree
