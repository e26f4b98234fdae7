// Every model's geometry (native/README.md, "Geometry"): per leaf, the surfel its samples lie on
// (lightfield/leaf_surface.h) and, where the samples call for it, a linear colour term across the
// surfel that keeps texture and shadow edges inside a leaf. Stored in 9 bytes per leaf plus 12
// bytes per leaf with a colour term and one bit per leaf saying which have one.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "geometry/tangent_basis.h"
#include "lightfield/leaf_surface.h"
#include "util/bytes.h"
#include "util/status.h"

namespace lumitree {

class Surfels {
 public:
  // Extents are stored as int8 multiples of voxel / kExtentSteps: 1/32 of a voxel, up to ±3.97
  // voxels, which covers the bounds of the plane's section of the voxel grown by its margin (at
  // most √3 (1 + 2 margin) voxels from a point inside it).
  static constexpr float kExtentSteps = 32.0f;
  static constexpr size_t kBytesPerLeaf =
      2 * sizeof(int16_t) + sizeof(uint8_t) + 4 * sizeof(int8_t);
  static constexpr size_t kBytesPerColourTerm = 6 * sizeof(uint16_t);  // 3 x 2 half floats

  Surfels() = default;
  explicit Surfels(double voxel_m) : voxel_m_(static_cast<float>(voxel_m)) {}

  // Room for `leaves` leaves, and `colour_terms` colour terms, without regrowing.
  void Reserve(size_t leaves, size_t colour_terms = 0);
  // Appends a leaf; the extent is rounded outwards to the stored steps.
  void Add(const LeafSurface& surface);
  // Appends leaves [begin, end) of `other` (of the same voxel) as they are, colour terms included.
  void AppendLeaves(const Surfels& other, size_t begin, size_t end);
  // The colour term of `leaf`: linear radiance per metre along the tangent u and v axes. Zero
  // removes it. Stored as half floats per voxel, so it reads back rounded.
  void SetColourTerm(size_t leaf, const Eigen::Matrix<float, 3, 2>& rgb_per_m);

  size_t size() const { return normal_.size(); }
  // Leaves that have a colour term (term_ may keep a cleared slot after SetColourTerm removes one).
  size_t colour_terms() const;
  const Eigen::Vector3f& normal(size_t leaf) const { return normal_[leaf]; }
  const TangentBasis& basis(size_t leaf) const { return basis_[leaf]; }
  // u_min, u_max, v_min, v_max, metres from the leaf's position in its tangent basis.
  const Eigen::Vector4f& extent_m(size_t leaf) const { return extent_m_[leaf]; }
  bool has_colour_term(size_t leaf) const { return term_index_[leaf] != kNoTerm; }
  // Radiance to add at tangent offset `uv_m` (zero for a leaf without a colour term). The term
  // is linear within half a voxel of the leaf's position along each axis and constant beyond,
  // where a rectangle grown towards its neighbours has no samples of its own.
  Eigen::Vector3f ColourDetail(size_t leaf, const Eigen::Vector2f& uv_m) const {
    const uint32_t t = term_index_[leaf];
    if (t == kNoTerm) return Eigen::Vector3f::Zero();
    const float half = 0.5f * voxel_m_;
    return term_[t] * uv_m.cwiseMax(-half).cwiseMin(half);
  }
  // World-frame offset of tangent offset `uv_m` from the leaf's position.
  Eigen::Vector3f OffsetOf(size_t leaf, const Eigen::Vector2f& uv_m) const {
    return basis_[leaf].u * uv_m.x() + basis_[leaf].v * uv_m.y();
  }
  // Asks the cache for what OffsetOf and ColourDetail read of `leaf`, ahead of the read: a
  // renderer shades the leaves in image order, not in the order they are stored.
  void Prefetch(size_t leaf) const {
    __builtin_prefetch(&basis_[leaf]);
    __builtin_prefetch(&term_index_[leaf]);
  }
  // Then, once its term's index has arrived, the colour term itself.
  void PrefetchColourTerm(size_t leaf) const {
    const uint32_t t = term_index_[leaf];
    if (t != kNoTerm) __builtin_prefetch(&term_[t]);
  }
  // Radius of the disc about the leaf's position that covers its extent.
  float DiscRadius(size_t leaf) const;

  size_t PayloadBytes() const;
  void Serialize(ByteWriter& out) const;
  static Result<Surfels> Deserialize(ByteReader& in, size_t leaves, double voxel_m);

 private:
  static constexpr uint32_t kNoTerm = 0xffffffffu;
  // Fills the decoded form of `leaf` from its stored form; the decoded vectors are sized already.
  void Decode(size_t leaf);
  void ResizeDecoded(size_t leaves);

  float voxel_m_ = 0.0f;
  // Stored form.
  std::vector<Eigen::Matrix<int16_t, 2, 1>> normal_oct_;
  std::vector<uint8_t> angle_steps_;
  std::vector<Eigen::Matrix<int8_t, 4, 1>> extent_steps_;
  // Decoded form, for rendering.
  std::vector<Eigen::Vector3f> normal_;
  std::vector<TangentBasis> basis_;
  std::vector<Eigen::Vector4f> extent_m_;
  std::vector<uint32_t> term_index_;              // per leaf, into term_, or kNoTerm
  std::vector<Eigen::Matrix<float, 3, 2>> term_;  // per metre, as read back from half floats
};

}  // namespace lumitree
