#include "appearance/sh_appearance.h"

#include <algorithm>

#include "appearance/sh_basis.h"
#include "util/check.h"

namespace lumitree {

ShAppearance::ShAppearance(int degree) : degree_(degree), per_leaf_(3 * ShCoefficients(degree)) {}

void ShAppearance::AddLeaf(const float* c) {
  coefficients_.insert(coefficients_.end(), c, c + per_leaf_);
}

void ShAppearance::AppendLeaves(const Appearance& other, size_t begin, size_t end) {
  const auto& from = dynamic_cast<const ShAppearance&>(other);
  LUMITREE_CHECK(from.per_leaf_ == per_leaf_);
  for (size_t leaf = begin; leaf < end; ++leaf)
    AddLeaf(from.coefficients_.data() + leaf * per_leaf_);
}

Eigen::Vector3f ShAppearance::Radiance(size_t leaf, const Eigen::Vector3f&,
                                       const Eigen::Vector3d& dir) const {
  double basis[16];
  ShBasis(degree_, dir, basis);
  const float* c = coefficients_.data() + leaf * per_leaf_;
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int k = 0; k < per_leaf_ / 3; ++k) {
    out += basis[k] * Eigen::Vector3d(c[3 * k], c[3 * k + 1], c[3 * k + 2]);
  }
  return out.cwiseMax(0.0).cast<float>();
}

void ShAppearance::Serialize(ByteWriter& out) const {
  out.PutBytes(coefficients_.data(), coefficients_.size() * sizeof(float));
}

Result<std::unique_ptr<Appearance>> ShAppearance::Deserialize(int degree, ByteReader& in,
                                                              size_t leaves) {
  auto a = std::make_unique<ShAppearance>(degree);
  if (!in.Holds(leaves, a->per_leaf_ * sizeof(float)))
    return Status::Error("sh payload: truncated");
  a->coefficients_.resize(leaves * a->per_leaf_);
  if (!in.GetBytes(a->coefficients_.data(), a->coefficients_.size() * sizeof(float))) {
    return Status::Error("sh payload: truncated");
  }
  if (!std::all_of(a->coefficients_.begin(), a->coefficients_.end(),
                   [](float v) { return std::isfinite(v); })) {
    return Status::Error("sh payload: non-finite coefficient");
  }
  return std::unique_ptr<Appearance>(std::move(a));
}

std::vector<std::string> ShAppearance::PlyFloatNames() const {
  std::vector<std::string> names;
  for (int k = 0; k < per_leaf_ / 3; ++k) {
    for (const char* ch : {"r", "g", "b"}) names.push_back("sh" + std::to_string(k) + "_" + ch);
  }
  return names;
}

void ShAppearance::PlyFloats(size_t leaf, float* out) const {
  std::copy_n(coefficients_.data() + leaf * per_leaf_, per_leaf_, out);
}

}  // namespace lumitree
