#include "appearance/surfels.h"

#include <algorithm>
#include <cmath>

#include "geometry/octahedral.h"
#include "util/check.h"

namespace lumitree {
namespace {

int8_t StepsDown(float x) {
  return static_cast<int8_t>(std::clamp(std::floor(x), -128.0f, 127.0f));
}
int8_t StepsUp(float x) { return static_cast<int8_t>(std::clamp(std::ceil(x), -128.0f, 127.0f)); }

// Half floats hold up to 65504; a colour term past that (radiance per voxel) is no colour term.
constexpr float kHalfMax = 65504.0f;

}  // namespace

void Surfels::Reserve(size_t leaves, size_t colour_terms) {
  normal_oct_.reserve(leaves);
  angle_steps_.reserve(leaves);
  extent_steps_.reserve(leaves);
  term_index_.reserve(leaves);
  normal_.reserve(leaves);
  basis_.reserve(leaves);
  extent_m_.reserve(leaves);
  term_.reserve(colour_terms);
}

void Surfels::Add(const LeafSurface& surface) {
  normal_oct_.push_back(EncodeOctahedral(surface.normal));
  angle_steps_.push_back(surface.angle_steps);
  const Eigen::Vector4f steps = surface.extent_m * (kExtentSteps / voxel_m_);
  extent_steps_.push_back(
      {StepsDown(steps(0)), StepsUp(steps(1)), StepsDown(steps(2)), StepsUp(steps(3))});
  term_index_.push_back(kNoTerm);
  ResizeDecoded(normal_oct_.size());
  Decode(normal_oct_.size() - 1);
}

void Surfels::AppendLeaves(const Surfels& other, size_t begin, size_t end) {
  LUMITREE_CHECK(other.voxel_m_ == voxel_m_ && begin <= end && end <= other.size());
  const auto append = [&](auto& to, const auto& from) {
    to.insert(to.end(), from.begin() + begin, from.begin() + end);
  };
  append(normal_oct_, other.normal_oct_);
  append(angle_steps_, other.angle_steps_);
  append(extent_steps_, other.extent_steps_);
  append(normal_, other.normal_);
  append(basis_, other.basis_);
  append(extent_m_, other.extent_m_);
  for (size_t leaf = begin; leaf < end; ++leaf) {
    const uint32_t t = other.term_index_[leaf];
    term_index_.push_back(t == kNoTerm ? kNoTerm : static_cast<uint32_t>(term_.size()));
    if (t != kNoTerm) term_.push_back(other.term_[t]);
  }
}

void Surfels::ResizeDecoded(size_t leaves) {
  normal_.resize(leaves);
  basis_.resize(leaves);
  extent_m_.resize(leaves);
}

void Surfels::Decode(size_t leaf) {
  normal_[leaf] = DecodeOctahedral(normal_oct_[leaf]);
  basis_[leaf] = LeafSurface::SurfelBasis(normal_[leaf], angle_steps_[leaf]);
  extent_m_[leaf] = extent_steps_[leaf].cast<float>() * (voxel_m_ / kExtentSteps);
}

void Surfels::SetColourTerm(size_t leaf, const Eigen::Matrix<float, 3, 2>& rgb_per_m) {
  // Round through the stored form so that what renders now is what renders after a reload.
  Eigen::Matrix<float, 3, 2> per_voxel = rgb_per_m * voxel_m_;
  const bool keep = per_voxel.allFinite() && per_voxel.cwiseAbs().maxCoeff() < kHalfMax &&
                    !per_voxel.isZero(0.0f);
  if (!keep) {
    if (term_index_[leaf] != kNoTerm) term_[term_index_[leaf]].setZero();
    term_index_[leaf] = kNoTerm;
    return;
  }
  for (int k = 0; k < 6; ++k) per_voxel(k) = static_cast<float>(Eigen::half(per_voxel(k)));
  if (term_index_[leaf] == kNoTerm) {
    term_index_[leaf] = static_cast<uint32_t>(term_.size());
    term_.emplace_back();
  }
  term_[term_index_[leaf]] = per_voxel / voxel_m_;
}

float Surfels::DiscRadius(size_t leaf) const {
  const Eigen::Vector4f& e = extent_m_[leaf];
  const float u = std::max(-e(0), e(1)), v = std::max(-e(2), e(3));
  return std::sqrt(u * u + v * v);
}

size_t Surfels::colour_terms() const {
  size_t terms = 0;
  for (uint32_t t : term_index_) terms += t != kNoTerm;
  return terms;
}

size_t Surfels::PayloadBytes() const {
  return size() * kBytesPerLeaf + (size() + 7) / 8 + colour_terms() * kBytesPerColourTerm;
}

void Surfels::Serialize(ByteWriter& out) const {
  for (size_t i = 0; i < size(); ++i) {
    out.Put<int16_t>(normal_oct_[i].x());
    out.Put<int16_t>(normal_oct_[i].y());
    out.Put<uint8_t>(angle_steps_[i]);
    out.PutBytes(extent_steps_[i].data(), 4);
  }
  for (size_t byte = 0; byte < (size() + 7) / 8; ++byte) {
    uint8_t bits = 0;
    for (size_t b = 0; b < 8 && 8 * byte + b < size(); ++b) {
      if (has_colour_term(8 * byte + b)) bits |= uint8_t(1u << b);
    }
    out.Put<uint8_t>(bits);
  }
  for (size_t i = 0; i < size(); ++i) {
    if (!has_colour_term(i)) continue;
    const Eigen::Matrix<float, 3, 2> per_voxel = term_[term_index_[i]] * voxel_m_;
    for (int k = 0; k < 6; ++k)
      out.Put<uint16_t>(Eigen::numext::bit_cast<uint16_t>(Eigen::half(per_voxel(k))));
  }
}

Result<Surfels> Surfels::Deserialize(ByteReader& in, size_t leaves, double voxel_m) {
  if (!in.Holds(leaves, kBytesPerLeaf)) return Status::Error("surfels: truncated");
  Surfels s(voxel_m);
  s.normal_oct_.resize(leaves);
  s.angle_steps_.resize(leaves);
  s.extent_steps_.resize(leaves);
  s.term_index_.assign(leaves, kNoTerm);
  s.ResizeDecoded(leaves);
  for (size_t i = 0; i < leaves; ++i) {
    if (!in.Get(&s.normal_oct_[i].x()) || !in.Get(&s.normal_oct_[i].y()) ||
        !in.Get(&s.angle_steps_[i]) || !in.GetBytes(s.extent_steps_[i].data(), 4)) {
      return Status::Error("surfels: truncated");
    }
    const auto& e = s.extent_steps_[i];
    if (e(0) > e(1) || e(2) > e(3))
      return Status::Error("surfels: leaf " + std::to_string(i) + ": empty extent");
    s.Decode(i);
  }
  std::vector<uint8_t> bits((leaves + 7) / 8);
  if (!in.GetBytes(bits.data(), bits.size()))
    return Status::Error("surfels: truncated colour-term mask");
  for (size_t i = 0; i < leaves; ++i) {
    if (!(bits[i / 8] >> (i % 8) & 1u)) continue;
    Eigen::Matrix<float, 3, 2> per_voxel;
    for (int k = 0; k < 6; ++k) {
      uint16_t h = 0;
      if (!in.Get(&h)) return Status::Error("surfels: truncated colour terms");
      per_voxel(k) = static_cast<float>(Eigen::numext::bit_cast<Eigen::half>(h));
    }
    if (!per_voxel.allFinite()) {
      return Status::Error("surfels: leaf " + std::to_string(i) + ": colour term not finite");
    }
    s.term_index_[i] = static_cast<uint32_t>(s.term_.size());
    s.term_.push_back(per_voxel / static_cast<float>(voxel_m));
  }
  return s;
}

}  // namespace lumitree
