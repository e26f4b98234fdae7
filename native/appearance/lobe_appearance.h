// --method phong and --method auto: per leaf zero or more Phong lobes over the background
// (the thesis, §3.3). Stored per leaf: a lobe count (uint8), then per lobe the centre direction
// (3 x float32, unit, world), the colour (3 x float32, linear, above the background) and the
// exponent (float32): 28 bytes a lobe, 1 byte a leaf.
#pragma once

#include <span>
#include <vector>

#include "appearance/appearance.h"
#include "appearance/phong_lobe.h"

namespace lumitree {

class LobeAppearance final : public Appearance {
 public:
  static constexpr size_t kBytesPerLobe = 7 * sizeof(float);
  static constexpr int kMaxLobes = 4;  // per leaf
  static constexpr int kPlyLobes = 2;  // lobe slots in the PLY export (brightest first)
  static constexpr size_t kPlyLobeColumns = 1 + 7 * kPlyLobes;  // lobe_count, then 7 a slot
  // The PLY lobe columns: their names, and one leaf's values from its lobes (brightest first).
  // Shared with the global model, whose predicted lobes take the same slots.
  static std::vector<std::string> PlyLobeColumnNames();
  static void WritePlyLobes(std::span<const PhongLobe> lobes, float* out);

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
  size_t PayloadBytes() const override;
  void Serialize(ByteWriter& out) const override;
  static Result<std::unique_ptr<Appearance>> Deserialize(Method method, ByteReader& in,
                                                         size_t leaf_count);
  std::vector<std::string> PlyFloatNames() const override;
  void PlyFloats(size_t leaf, float* out) const override;

  const PhongLobe& lobe(size_t leaf, size_t k) const { return lobes_[offset_[leaf] + k]; }

 private:
  Method method_;
  std::vector<uint32_t> offset_{0};
  std::vector<PhongLobe> lobes_;
};

}  // namespace lumitree
