// --method intuitive (the thesis, §3.2): at most one highlight per leaf, drawn in the direction
// quadtree's disk: inside the plateau radius the highlight colour, falling linearly to the
// background at the highlight radius, background beyond. Radii and centre are in disk units (1 =
// polar angle pi). The thesis leaves the shape between the two radii open; a linear fall is the
// simplest that joins them. Stored per leaf: a flag (uint8), and when set the centre (2 x float32),
// the colour above the background (3 x float32) and the two radii (2 x float32): 28 bytes.
#pragma once

#include <optional>
#include <vector>

#include "appearance/appearance.h"
#include "geometry/direction_map.h"

namespace lumitree {

struct IntuitiveHighlight {
  Eigen::Vector2f centre_disk = Eigen::Vector2f::Zero();
  Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
  float plateau_radius = 0.0f;
  float highlight_radius = 0.0f;  // >= plateau_radius
};

class IntuitiveAppearance final : public Appearance {
 public:
  static constexpr size_t kBytesPerHighlight = 7 * sizeof(float);

  void AddLeaf(const std::optional<IntuitiveHighlight>& highlight);

  Method method() const override { return Method::kIntuitive; }
  Eigen::Vector3f Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                           const Eigen::Vector3d& dir_to_camera_in_world) const override;
  size_t LobeCount(size_t leaf) const override { return index_[leaf] >= 0 ? 1 : 0; }
  std::unique_ptr<Appearance> NewEmpty() const override {
    return std::make_unique<IntuitiveAppearance>();
  }
  void AppendLeaves(const Appearance& other, size_t begin, size_t end) override;
  size_t PayloadBytes() const override {
    return index_.size() * sizeof(uint8_t) + highlights_.size() * kBytesPerHighlight;
  }
  void Serialize(ByteWriter& out) const override;
  static Result<std::unique_ptr<Appearance>> Deserialize(ByteReader& in, size_t leaves);
  std::vector<std::string> PlyFloatNames() const override;
  void PlyFloats(size_t leaf, float* out) const override;

 private:
  DirectionFrame frame_;        // the thesis's +Z axis
  std::vector<int32_t> index_;  // per leaf: index into highlights_, or -1
  std::vector<IntuitiveHighlight> highlights_;
};

}  // namespace lumitree
