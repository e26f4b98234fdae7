#include "appearance/intuitive_appearance.h"

#include <cmath>

namespace lumitree {

void IntuitiveAppearance::AddLeaf(const std::optional<IntuitiveHighlight>& h) {
  if (h) {
    index_.push_back(static_cast<int32_t>(highlights_.size()));
    highlights_.push_back(*h);
  } else {
    index_.push_back(-1);
  }
}

void IntuitiveAppearance::AppendLeaves(const Appearance& other, size_t begin, size_t end) {
  const auto& from = dynamic_cast<const IntuitiveAppearance&>(other);
  for (size_t leaf = begin; leaf < end; ++leaf) {
    const int32_t i = from.index_[leaf];
    AddLeaf(i >= 0 ? std::optional(from.highlights_[i]) : std::nullopt);
  }
}

Eigen::Vector3f IntuitiveAppearance::Radiance(size_t leaf, const Eigen::Vector3f& bg,
                                              const Eigen::Vector3d& dir) const {
  if (index_[leaf] < 0) return bg;
  const IntuitiveHighlight& h = highlights_[index_[leaf]];
  const float d = (frame_.ToDisk(dir).cast<float>() - h.centre_disk).norm();
  if (d <= h.plateau_radius) return bg + h.rgb;
  if (d >= h.highlight_radius) return bg;
  const float t = (h.highlight_radius - d) / (h.highlight_radius - h.plateau_radius);
  return bg + t * h.rgb;
}

void IntuitiveAppearance::Serialize(ByteWriter& out) const {
  for (int32_t i : index_) out.Put<uint8_t>(i >= 0 ? 1 : 0);
  for (const auto& h : highlights_) {
    out.PutBytes(h.centre_disk.data(), 2 * sizeof(float));
    out.PutBytes(h.rgb.data(), 3 * sizeof(float));
    out.Put<float>(h.plateau_radius);
    out.Put<float>(h.highlight_radius);
  }
}

Result<std::unique_ptr<Appearance>> IntuitiveAppearance::Deserialize(ByteReader& in,
                                                                     size_t leaves) {
  auto a = std::make_unique<IntuitiveAppearance>();
  int32_t next = 0;
  for (size_t i = 0; i < leaves; ++i) {
    uint8_t flag = 0;
    if (!in.Get(&flag) || flag > 1) return Status::Error("intuitive payload: bad leaf flags");
    a->index_.push_back(flag ? next++ : -1);
  }
  a->highlights_.resize(next);
  for (auto& h : a->highlights_) {
    if (!in.GetBytes(h.centre_disk.data(), 2 * sizeof(float)) ||
        !in.GetBytes(h.rgb.data(), 3 * sizeof(float)) || !in.Get(&h.plateau_radius) ||
        !in.Get(&h.highlight_radius)) {
      return Status::Error("intuitive payload: truncated");
    }
    if (!h.centre_disk.allFinite() || !h.rgb.allFinite() || !std::isfinite(h.plateau_radius) ||
        !(h.highlight_radius > h.plateau_radius) || h.plateau_radius < 0) {
      return Status::Error("intuitive payload: invalid highlight");
    }
  }
  return std::unique_ptr<Appearance>(std::move(a));
}

std::vector<std::string> IntuitiveAppearance::PlyFloatNames() const {
  return {"hl_present", "hl_centre_u", "hl_centre_v",       "hl_r",
          "hl_g",       "hl_b",        "hl_plateau_radius", "hl_radius"};
}

void IntuitiveAppearance::PlyFloats(size_t leaf, float* out) const {
  if (index_[leaf] < 0) {
    for (int k = 0; k < 8; ++k) out[k] = 0.0f;
    out[7] = 1e-6f;
    return;
  }
  const IntuitiveHighlight& h = highlights_[index_[leaf]];
  out[0] = 1.0f;
  out[1] = h.centre_disk.x();
  out[2] = h.centre_disk.y();
  out[3] = h.rgb.x();
  out[4] = h.rgb.y();
  out[5] = h.rgb.z();
  out[6] = h.plateau_radius;
  out[7] = h.highlight_radius;
}

}  // namespace lumitree
