// --method phong and --method auto: per leaf zero or more Phong lobes over the background
// (the thesis, §3.3). Stored per leaf: a lobe count (uint8), then per lobe the centre direction
// (3 x float32, unit, world), the colour (3 x float32, linear, above the background) and the
// exponent (float32): 28 bytes a lobe, 1 byte a leaf.
#pragma once

#include <algorithm>
#include <span>
#include <vector>

#include "appearance/appearance.h"
#include "appearance/phong_lobe.h"

namespace lumitree {

class LobeAppearance final : public Appearance {
 public:
  static constexpr size_t kBytesPerLobe = 7 * sizeof(float);
  static constexpr int kMaxLobes = 4;  // per leaf
  // Lobe slots in the PLY export: at least this many, and as many as the model's fullest leaf
  // has, so that no lobe is dropped on export (blender_addon/README.md, "Import").
  static constexpr size_t kMinPlyLobes = 2;
  static constexpr size_t PlyLobeColumns(size_t slots) { return 1 + 7 * slots; }
  // The PLY lobe columns for `slots` slots (lobe_count, then 7 a slot): their names, and one
  // leaf's values from its lobes. Shared with the global model, whose predicted lobes take the
  // same slots.
  static std::vector<std::string> PlyLobeColumnNames(size_t slots);
  static void WritePlyLobes(std::span<const PhongLobe> lobes, size_t slots, float* out);

  explicit LobeAppearance(Method method) : method_(method) {}
  // Leaves must be added in order.
  void AddLeaf(const std::vector<PhongLobe>& lobes);

  Method method() const override { return method_; }
  Eigen::Vector3f Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                           const Eigen::Vector3d& dir_to_camera_in_world) const override;
  size_t LobeCount(size_t leaf) const override { return offset_[leaf + 1] - offset_[leaf]; }
  std::vector<PhongLobe> PerPointLobes(size_t leaf) const override {
    return {lobes_.begin() + offset_[leaf], lobes_.begin() + offset_[leaf + 1]};
  }
  std::unique_ptr<Appearance> NewEmpty() const override {
    return std::make_unique<LobeAppearance>(method_);
  }
  void AppendLeaves(const Appearance& other, size_t begin, size_t end) override;
  size_t PayloadBytes() const override;
  void Serialize(ByteWriter& out) const override;
  static Result<std::unique_ptr<Appearance>> Deserialize(Method method, ByteReader& in,
                                                         size_t leaf_count);
  std::vector<std::string> PlyFloatNames() const override;
  void PlyFloats(size_t leaf, float* out) const override;

  const PhongLobe& lobe(size_t leaf, size_t k) const { return lobes_[offset_[leaf] + k]; }
  size_t PlySlots() const { return std::max(kMinPlyLobes, max_lobes_); }

 private:
  Method method_;
  size_t max_lobes_ = 0;  // in any one leaf
  std::vector<uint32_t> offset_{0};
  std::vector<PhongLobe> lobes_;
};

}  // namespace lumitree
