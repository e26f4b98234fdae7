// One light-field sample (the thesis, §2.3), stored in 28 bytes (native/README.md, "Samples"):
// there is one per surface pixel of every train view, so the sample is what reconstruction's
// memory scales with.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <bit>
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
//    Until its leaf's surfel exists, the same four bytes hold the float distance from the point
//    to the camera instead, from which the build recomputes the point (native/README.md,
//    "Samples"): the build keeps no point of its own.
class LightFieldSample {
 public:
  LightFieldSample() = default;
  LightFieldSample(const Eigen::Vector3f& rgb, const Eigen::Vector3f& dir_to_camera,
                   uint32_t view) {
    rgb_ = rgb;
    EncodeDirection(dir_to_camera);
    view_ = view;
  }
  // A sample seen at `distance_m` from its camera, before its leaf is built.
  LightFieldSample(const Eigen::Vector3f& rgb, const Eigen::Vector3f& dir_to_camera, uint32_t view,
                   float distance_m)
      : LightFieldSample(rgb, dir_to_camera, view) {
    surface_bits_ = std::bit_cast<uint32_t>(distance_m);
  }

  const Eigen::Vector3f& rgb() const { return rgb_; }
  // Unit length.
  Eigen::Vector3f dir_to_camera() const { return Decode(oct_[0], oct_[1]); }
  uint32_t view() const { return view_; }
  // Where on the leaf's surfel the sample was seen: its offset from the leaf's mean point in the
  // leaf's tangent basis (lightfield/leaf_surface.h), metres. Zero until the leaf is built.
  Eigen::Vector2f uv_m() const {
    return {
        static_cast<float>(std::bit_cast<Eigen::half>(static_cast<uint16_t>(surface_bits_))),
        static_cast<float>(std::bit_cast<Eigen::half>(static_cast<uint16_t>(surface_bits_ >> 16)))};
  }
  // Only before set_uv_m: the distance from the point to the camera, metres.
  float distance_m() const { return std::bit_cast<float>(surface_bits_); }
  void set_uv_m(const Eigen::Vector2f& uv_m) {
    surface_bits_ = uint32_t{std::bit_cast<uint16_t>(Eigen::half(uv_m.x()))} |
                    uint32_t{std::bit_cast<uint16_t>(Eigen::half(uv_m.y()))} << 16;
  }

 private:
  static constexpr double kOctSteps = 2147483647.0;

  // Written out, not Eigen's normalized(): Eigen may split a 3-vector's sum of squares at a
  // runtime alignment boundary, so the same direction could round differently where it is
  // decoded, and the build recomputes points from directions in several places that must agree
  // to the bit (native/README.md, "Samples").
  static Eigen::Vector3f Decode(int32_t a, int32_t b) {
    double x = a / kOctSteps, y = b / kOctSteps;
    const double z = 1.0 - std::abs(x) - std::abs(y);
    if (z < 0.0) {
      const double fx = (1.0 - std::abs(y)) * std::copysign(1.0, x);
      y = (1.0 - std::abs(x)) * std::copysign(1.0, y);
      x = fx;
    }
    const double norm = std::sqrt((x * x + y * y) + z * z);
    return {static_cast<float>(x / norm), static_cast<float>(y / norm),
            static_cast<float>(z / norm)};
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
  // The surfel offset's two half floats (u low, v high), or the distance as a float.
  uint32_t surface_bits_ = 0;
};

static_assert(sizeof(LightFieldSample) == 28);

}  // namespace lumitree
