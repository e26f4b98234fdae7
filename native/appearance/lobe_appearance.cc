#include "appearance/lobe_appearance.h"

#include <cmath>

#include "util/check.h"

namespace lumitree {

void LobeAppearance::AddLeaf(const std::vector<PhongLobe>& lobes) {
  // Stored as a u8 count, which the reader refuses above kMaxLobes.
  LUMITREE_CHECK(lobes.size() <= static_cast<size_t>(kMaxLobes));
  lobes_.insert(lobes_.end(), lobes.begin(), lobes.end());
  offset_.push_back(static_cast<uint32_t>(lobes_.size()));
  max_lobes_ = std::max(max_lobes_, lobes.size());
}

void LobeAppearance::AppendLeaves(const Appearance& other, size_t begin, size_t end) {
  const auto& from = dynamic_cast<const LobeAppearance&>(other);
  for (size_t leaf = begin; leaf < end; ++leaf) AddLeaf(from.PerPointLobes(leaf));
}

Eigen::Vector3f LobeAppearance::Radiance(size_t leaf, const Eigen::Vector3f& background_rgb,
                                         const Eigen::Vector3d& dir) const {
  Eigen::Vector3f out = background_rgb;
  for (uint32_t i = offset_[leaf]; i < offset_[leaf + 1]; ++i) out += lobes_[i].Radiance(dir);
  return out;
}

size_t LobeAppearance::PayloadBytes() const {
  return (offset_.size() - 1) * sizeof(uint8_t) + lobes_.size() * kBytesPerLobe;
}

void LobeAppearance::Serialize(ByteWriter& out) const {
  for (size_t leaf = 0; leaf + 1 < offset_.size(); ++leaf) {
    out.Put<uint8_t>(static_cast<uint8_t>(offset_[leaf + 1] - offset_[leaf]));
  }
  for (const auto& l : lobes_) {
    out.PutBytes(l.centre_dir.data(), 3 * sizeof(float));
    out.PutBytes(l.rgb.data(), 3 * sizeof(float));
    out.Put<float>(l.exponent);
  }
}

Result<std::unique_ptr<Appearance>> LobeAppearance::Deserialize(Method method, ByteReader& in,
                                                                size_t leaves) {
  auto a = std::make_unique<LobeAppearance>(method);
  uint64_t total = 0;
  for (size_t leaf = 0; leaf < leaves; ++leaf) {
    uint8_t count = 0;
    if (!in.Get(&count)) return Status::Error("lobe payload: truncated lobe counts");
    if (count > kMaxLobes) return Status::Error("lobe payload: too many lobes in a leaf");
    total += count;
    a->offset_.push_back(static_cast<uint32_t>(total));
    a->max_lobes_ = std::max<size_t>(a->max_lobes_, count);
  }
  if (!in.Holds(total, kBytesPerLobe)) return Status::Error("lobe payload: truncated");
  a->lobes_.resize(total);
  for (auto& l : a->lobes_) {
    if (!in.GetBytes(l.centre_dir.data(), 3 * sizeof(float)) ||
        !in.GetBytes(l.rgb.data(), 3 * sizeof(float)) || !in.Get(&l.exponent)) {
      return Status::Error("lobe payload: truncated");
    }
    if (!l.centre_dir.allFinite() || !l.rgb.allFinite() || !std::isfinite(l.exponent) ||
        std::abs(l.centre_dir.norm() - 1.0f) > 1e-3f || l.exponent < 0.0f) {
      return Status::Error("lobe payload: invalid lobe");
    }
  }
  return std::unique_ptr<Appearance>(std::move(a));
}

std::vector<std::string> LobeAppearance::PlyLobeColumnNames(size_t slots) {
  std::vector<std::string> names = {"lobe_count"};
  for (size_t k = 0; k < slots; ++k) {
    const std::string p = "lobe" + std::to_string(k) + "_";
    for (const char* f : {"dir_x", "dir_y", "dir_z", "r", "g", "b", "exponent"})
      names.push_back(p + f);
  }
  return names;
}

void LobeAppearance::WritePlyLobes(std::span<const PhongLobe> lobes, size_t slots, float* out) {
  LUMITREE_CHECK(lobes.size() <= slots);  // callers size `slots` to hold every lobe
  const size_t n = lobes.size();
  out[0] = static_cast<float>(n);
  for (size_t k = 0; k < slots; ++k) {
    float* o = out + 1 + 7 * k;
    if (k < n) {
      const PhongLobe& l = lobes[k];
      for (int c = 0; c < 3; ++c) o[c] = l.centre_dir[c];
      for (int c = 0; c < 3; ++c) o[3 + c] = l.rgb[c];
      o[6] = l.exponent;
    } else {
      // An absent lobe: zero colour, a valid direction and exponent, so shaders need no branch.
      o[0] = 0.0f, o[1] = 0.0f, o[2] = 1.0f, o[3] = o[4] = o[5] = 0.0f, o[6] = 1.0f;
    }
  }
}

std::vector<std::string> LobeAppearance::PlyFloatNames() const {
  return PlyLobeColumnNames(PlySlots());
}

void LobeAppearance::PlyFloats(size_t leaf, float* out) const {
  WritePlyLobes({lobes_.data() + offset_[leaf], LobeCount(leaf)}, PlySlots(), out);
}

}  // namespace lumitree
