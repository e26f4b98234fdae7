#include "appearance/raw_appearance.h"

#include <cmath>

namespace lumitree {

void RawAppearance::AddLeaf(const DirectionQuadtree& quadtree) {
  elements_.insert(elements_.end(), quadtree.elements().begin(), quadtree.elements().end());
  offset_.push_back(elements_.size());
}

Eigen::Vector3f RawAppearance::Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                                        const Eigen::Vector3d& dir_to_camera_in_world) const {
  const Eigen::Vector2d disk = frame_.ToDisk(dir_to_camera_in_world);
  const QuadtreeElement* best = nullptr;
  double best_d2 = 0.0;
  for (const auto& e : ElementsOf(leaf)) {
    const double d2 = (DirectionQuadtree::ElementCentre(e.x, e.y, edge_) - disk).squaredNorm();
    if (!best || d2 < best_d2) {
      best = &e;
      best_d2 = d2;
    }
  }
  return best ? best->rgb : background_rgb;
}

size_t RawAppearance::PayloadBytes() const {
  return sizeof(int32_t) + (offset_.size() - 1) * sizeof(uint32_t) +
         elements_.size() * kBytesPerElement;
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
    raw->offset_.push_back(total);
  }
  if (total * kBytesPerElement > in.remaining()) return Status::Error("raw payload: truncated");
  raw->elements_.resize(total);
  for (auto& e : raw->elements_) {
    if (!in.Get(&e.x) || !in.Get(&e.y) || !in.GetBytes(e.rgb.data(), 3 * sizeof(float))) {
      return Status::Error("raw payload: truncated");
    }
    if (e.x >= edge || e.y >= edge || !e.rgb.allFinite()) {
      return Status::Error("raw payload: element out of range or not finite");
    }
    e.count = 1;
  }
  return std::unique_ptr<Appearance>(std::move(raw));
}

void RawAppearance::PlyFloats(size_t leaf, float* out) const {
  out[0] = static_cast<float>(offset_[leaf + 1] - offset_[leaf]);
}

}  // namespace lumitree
