// One light-field sample (the thesis, §2.3), stored in 24 bytes (native/README.md, "Samples"):
// there is one per surface pixel of every train view, so the sample is what reconstruction's
// memory scales with.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace lumitree {

// The colour a train view saw at a surface point, the unit direction from that point towards the
// camera (world frame), the view, and where on the leaf's surfel the point lies.
//  - Colour: three floats. Half floats were tried and are not enough: rounding to 11 bits makes
//    over half of a quiet leaf's samples equal, and the robust background (its median and MAD,
//    appearance/background.h) then sees no spread at all; `sharp_highlight` lost its light.
//  - Direction: octahedral, 16 bits per axis (Cigolle et al. 2014, "A Survey of Efficient
//    Representations for Independent Unit Vectors"), the nearest of the four grid points
//    around it: within 4.3e-5 rad of the direction (tests/native/lightfield/sample_test.cc).
//  - View: 16 bits, so a dataset has at most kMaxViews frames.
//  - Surfel offset: two half floats, metres.
class LightFieldSample {
 public:
  static constexpr uint32_t kMaxViews = 1u << 16;

  LightFieldSample() = default;
  LightFieldSample(const Eigen::Vector3f& rgb, const Eigen::Vector3f& dir_to_camera,
                   uint32_t view) {
    rgb_ = rgb;
    EncodeDirection(dir_to_camera);
    view_ = static_cast<uint16_t>(view);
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
  static constexpr float kOctSteps = 32767.0f;

  static Eigen::Vector3f Decode(int16_t a, int16_t b) {
    const float x = a / kOctSteps, y = b / kOctSteps;
    Eigen::Vector3f d(x, y, 1.0f - std::abs(x) - std::abs(y));
    if (d.z() < 0.0f) {
      d.x() = (1.0f - std::abs(y)) * std::copysign(1.0f, x);
      d.y() = (1.0f - std::abs(x)) * std::copysign(1.0f, y);
    }
    return d.normalized();
  }

  // Of the four grid points around the direction's octahedral coordinates, the one that decodes
  // nearest to it: rounding each coordinate on its own can be up to twice as far.
  void EncodeDirection(const Eigen::Vector3f& d) {
    const Eigen::Vector2f oct = kOctSteps * Octahedral(d);
    // By distance, not cosine: a float cosine cannot tell angles below about 3e-4 rad apart.
    float best = std::numeric_limits<float>::infinity();
    for (int da = 0; da < 2; ++da) {
      for (int db = 0; db < 2; ++db) {
        const auto a =
            static_cast<int16_t>(std::clamp(std::floor(oct.x()) + da, -kOctSteps, kOctSteps));
        const auto b =
            static_cast<int16_t>(std::clamp(std::floor(oct.y()) + db, -kOctSteps, kOctSteps));
        const float distance = (Decode(a, b) - d).squaredNorm();
        if (distance < best) {
          best = distance;
          oct_[0] = a;
          oct_[1] = b;
        }
      }
    }
  }

  // The unit vector folded onto the octahedron |x| + |y| + |z| = 1 and flattened to [-1, 1]^2.
  static Eigen::Vector2f Octahedral(const Eigen::Vector3f& d) {
    const float l1 = std::abs(d.x()) + std::abs(d.y()) + std::abs(d.z());
    Eigen::Vector2f p(d.x() / l1, d.y() / l1);
    if (d.z() < 0.0f) {
      p = Eigen::Vector2f((1.0f - std::abs(p.y())) * std::copysign(1.0f, p.x()),
                          (1.0f - std::abs(p.x())) * std::copysign(1.0f, p.y()));
    }
    return p;
  }

  Eigen::Vector3f rgb_ = Eigen::Vector3f::Zero();
  int16_t oct_[2] = {0, 0};
  uint16_t view_ = 0;
  Eigen::half uv_m_[2] = {Eigen::half(0.0f), Eigen::half(0.0f)};
};

static_assert(sizeof(LightFieldSample) == 24);

}  // namespace lumitree
