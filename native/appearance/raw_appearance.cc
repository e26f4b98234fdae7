#include "appearance/raw_appearance.h"

#include <cmath>

#include "util/check.h"

namespace lumitree {

void RawAppearance::AddLeaf(const DirectionQuadtree& quadtree) {
  for (const auto& e : quadtree.elements()) {
    elements_.push_back(e);
    centre_.push_back(DirectionQuadtree::ElementCentre(e.x, e.y, edge_).cast<float>());
  }
  offset_.push_back(elements_.size());
}

void RawAppearance::AppendLeaves(const Appearance& other, size_t begin, size_t end) {
  const auto& from = dynamic_cast<const RawAppearance&>(other);
  LUMITREE_CHECK(from.edge_ == edge_);
  const uint64_t first = from.offset_[begin], last = from.offset_[end];
  elements_.insert(elements_.end(), from.elements_.begin() + first, from.elements_.begin() + last);
  centre_.insert(centre_.end(), from.centre_.begin() + first, from.centre_.begin() + last);
  for (size_t leaf = begin; leaf < end; ++leaf)
    offset_.push_back(offset_.back() + (from.offset_[leaf + 1] - from.offset_[leaf]));
}

Eigen::Vector3f RawAppearance::Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                                        const Eigen::Vector3d& dir_to_camera_in_world) const {
  const Eigen::Vector2f disk = frame_.ToDisk(dir_to_camera_in_world).cast<float>();
  const uint64_t begin = offset_[leaf], end = offset_[leaf + 1];
  if (begin == end) return background_rgb;
  uint64_t best = begin;
  float best_d2 = (centre_[begin] - disk).squaredNorm();
  for (uint64_t i = begin + 1; i < end; ++i) {
    const float d2 = (centre_[i] - disk).squaredNorm();
    if (d2 < best_d2) {
      best = i;
      best_d2 = d2;
    }
  }
  return elements_[best].rgb;
}

size_t RawAppearance::PayloadBytesFor(size_t leaves, size_t elements) {
  return sizeof(int32_t) + leaves * sizeof(uint32_t) + elements * kBytesPerElement;
}

size_t RawAppearance::PayloadBytes() const {
  return PayloadBytesFor(offset_.size() - 1, elements_.size());
}

void RawAppearance::Serialize(ByteWriter& out) const {
  out.Put<int32_t>(edge_);
  for (size_t leaf = 0; leaf + 1 < offset_.size(); ++leaf) {
    out.Put<uint32_t>(static_cast<uint32_t>(offset_[leaf + 1] - offset_[leaf]));
  }
  for (const auto& e : elements_) {
    out.Put<uint16_t>(e.x);
    out.Put<uint16_t>(e.y);
    out.PutBytes(e.rgb.data(), 3 * sizeof(float));
  }
}

Result<std::unique_ptr<Appearance>> RawAppearance::Deserialize(ByteReader& in, size_t leaves) {
  int32_t edge = 0;
  if (!in.Get(&edge) || !IsPowerOfTwo(edge) || edge > DirectionQuadtree::kMaxEdge) {
    return Status::Error("raw payload: quadtree edge missing or invalid");
  }
  auto raw = std::make_unique<RawAppearance>(edge, DirectionFrame());
  uint64_t total = 0;
  for (size_t leaf = 0; leaf < leaves; ++leaf) {
    uint32_t count = 0;
    if (!in.Get(&count)) return Status::Error("raw payload: truncated element counts");
    total += count;
    if (!in.Holds(total, kBytesPerElement)) return Status::Error("raw payload: truncated");
    raw->offset_.push_back(total);
  }
  raw->elements_.resize(total);
  raw->centre_.reserve(total);
  for (auto& e : raw->elements_) {
    if (!in.Get(&e.x) || !in.Get(&e.y) || !in.GetBytes(e.rgb.data(), 3 * sizeof(float))) {
      return Status::Error("raw payload: truncated");
    }
    if (e.x >= edge || e.y >= edge || !e.rgb.allFinite()) {
      return Status::Error("raw payload: element out of range or not finite");
    }
    e.count = 1;
    raw->centre_.push_back(DirectionQuadtree::ElementCentre(e.x, e.y, edge).cast<float>());
  }
  return std::unique_ptr<Appearance>(std::move(raw));
}

void RawAppearance::PlyFloats(size_t leaf, float* out) const {
  out[0] = static_cast<float>(offset_[leaf + 1] - offset_[leaf]);
}

}  // namespace lumitree
