// --method sh2 / sh3: per-leaf real spherical harmonics of degree 2 (9 coefficients per channel)
// or 3 (16), fitted by least squares: the view-dependent colour of PlenOctrees and 3D Gaussian
// Splatting, kept as the peer lumitree's lobes must beat. Stored: coefficients x 3 x float32 per
// leaf; evaluated radiance is clamped at 0 (SH ring below zero away from the samples).
#pragma once

#include <vector>

#include "appearance/appearance.h"

namespace lumitree {

class ShAppearance final : public Appearance {
 public:
  explicit ShAppearance(int degree);
  // `coefficients`: ShCoefficients(degree) x 3 values, coefficient-major (c0 r, g, b, c1 r, ...).
  void AddLeaf(const float* coefficients);

  Method method() const override { return degree_ == 2 ? Method::kSh2 : Method::kSh3; }
  Eigen::Vector3f Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                           const Eigen::Vector3d& dir_to_camera_in_world) const override;
  bool AddsBackground() const override { return false; }  // its coefficients hold it
  std::unique_ptr<Appearance> NewEmpty() const override {
    return std::make_unique<ShAppearance>(degree_);
  }
  void AppendLeaves(const Appearance& other, size_t begin, size_t end) override;
  size_t PayloadBytes() const override { return coefficients_.size() * sizeof(float); }
  void Serialize(ByteWriter& out) const override;
  static Result<std::unique_ptr<Appearance>> Deserialize(int degree, ByteReader& in, size_t leaves);
  std::vector<std::string> PlyFloatNames() const override;
  void PlyFloats(size_t leaf, float* out) const override;

  int degree() const { return degree_; }
  int per_leaf() const { return per_leaf_; }

 private:
  int degree_;
  int per_leaf_;  // floats per leaf
  std::vector<float> coefficients_;
};

}  // namespace lumitree
