// --method raw: keep each leaf's direction quadtree (the thesis, §2.2) and render by lookup of the
// nearest occupied element. The uncompressed reference every other model is measured against.
#pragma once

#include <span>
#include <vector>

#include "appearance/appearance.h"
#include "geometry/direction_map.h"
#include "lightfield/direction_quadtree.h"

namespace lumitree {

class RawAppearance final : public Appearance {
 public:
  // Stored per element: x, y (uint16 each) and the mean colour (3 x float32).
  static constexpr size_t kBytesPerElement = 2 * sizeof(uint16_t) + 3 * sizeof(float);

  RawAppearance(int edge_cells, DirectionFrame frame) : edge_(edge_cells), frame_(frame) {}
  void AddLeaf(const DirectionQuadtree& quadtree);

  Method method() const override { return Method::kRaw; }
  Eigen::Vector3f Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                           const Eigen::Vector3d& dir_to_camera_in_world) const override;
  bool AddsBackground() const override { return false; }  // its samples hold it
  std::unique_ptr<Appearance> NewEmpty() const override {
    return std::make_unique<RawAppearance>(edge_, frame_);
  }
  void AppendLeaves(const Appearance& other, size_t begin, size_t end) override;
  size_t PayloadBytes() const override;
  static size_t PayloadBytesFor(size_t leaves, size_t elements);
  void Serialize(ByteWriter& out) const override;
  static Result<std::unique_ptr<Appearance>> Deserialize(ByteReader& in, size_t leaf_count);

  std::vector<std::string> PlyFloatNames() const override { return {"raw_elements"}; }
  void PlyFloats(size_t leaf, float* out) const override;

  size_t element_count() const { return elements_.size(); }
  std::span<const QuadtreeElement> ElementsOf(size_t leaf) const {
    return {elements_.data() + offset_[leaf], elements_.data() + offset_[leaf + 1]};
  }

 private:
  int edge_;
  DirectionFrame frame_;
  std::vector<uint64_t> offset_{0};
  std::vector<QuadtreeElement> elements_;
  // Disk coordinates of each element's centre, derived from (x, y): the lookup's hot loop.
  std::vector<Eigen::Vector2f> centre_;
};

}  // namespace lumitree
