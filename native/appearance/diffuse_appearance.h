// --method diffuse: the background colour alone (the thesis, §3.2.1); no parameters beyond it.
#pragma once

#include <memory>

#include "appearance/appearance.h"

namespace lumitree {

class DiffuseAppearance final : public Appearance {
 public:
  Method method() const override { return Method::kDiffuse; }
  Eigen::Vector3f Radiance(size_t, const Eigen::Vector3f& background_rgb,
                           const Eigen::Vector3d&) const override {
    return background_rgb;
  }
  std::unique_ptr<Appearance> NewEmpty() const override {
    return std::make_unique<DiffuseAppearance>();
  }
  void AppendLeaves(const Appearance&, size_t, size_t) override {}  // nothing per leaf
  size_t PayloadBytes() const override { return 0; }
  void Serialize(ByteWriter&) const override {}
};

}  // namespace lumitree
