#include "appearance/model_terms.h"

#include <algorithm>
#include <cmath>

#include "util/check.h"

namespace lumitree {
namespace {

constexpr uint32_t kDeclared = 1u << 0, kShadowRays = 1u << 1, kClipLevel = 1u << 2,
                   kEnvironment = 1u << 3;
constexpr uint32_t kKnownFlags = kDeclared | kShadowRays | kClipLevel | kEnvironment;

}  // namespace

// UTF-8: nlohmann's strict dump throws on anything else.
bool ReconstructionTerms::IsPrintableNote(const std::string& note) {
  if (std::any_of(note.begin(), note.end(), [](char c) { return uint8_t(c) < 0x20; })) return false;
  try {
    (void)nlohmann::json(note).dump();
  } catch (const nlohmann::json::exception&) {
    return false;
  }
  return true;
}

nlohmann::json ReconstructionTerms::ToJson() const {
  return {{"declared", declared},
          {"shadow_rays", shadow_rays},
          {"environment", environment},
          {"clip_level", clip_level ? nlohmann::json(*clip_level) : nlohmann::json(nullptr)},
          {"notes", notes}};
}

void ReconstructionTerms::Serialize(ByteWriter& out) const {
  LUMITREE_CHECK(notes.size() <= kMaxNotes);
  const uint32_t flags = (declared ? kDeclared : 0) | (shadow_rays ? kShadowRays : 0) |
                         (clip_level ? kClipLevel : 0) | (environment ? kEnvironment : 0);
  out.Put<uint32_t>(flags);
  out.Put<double>(clip_level.value_or(0.0));
  out.Put<uint32_t>(static_cast<uint32_t>(notes.size()));
  for (const std::string& note : notes) {
    LUMITREE_CHECK(note.size() <= kMaxNoteBytes);
    out.Put<uint32_t>(static_cast<uint32_t>(note.size()));
    out.PutBytes(note.data(), note.size());
  }
}

size_t ReconstructionTerms::PayloadBytes() const {
  size_t bytes = 2 * sizeof(uint32_t) + sizeof(double);
  for (const std::string& note : notes) bytes += sizeof(uint32_t) + note.size();
  return bytes;
}

Result<ReconstructionTerms> ReconstructionTerms::Deserialize(ByteReader& in) {
  ReconstructionTerms t;
  uint32_t flags = 0, count = 0;
  double clip = 0.0;
  if (!in.Get(&flags) || !in.Get(&clip) || !in.Get(&count))
    return Status::Error("terms: truncated");
  if (flags & ~kKnownFlags) return Status::Error("terms: unknown flags " + std::to_string(flags));
  t.declared = flags & kDeclared;
  t.shadow_rays = flags & kShadowRays;
  t.environment = flags & kEnvironment;
  if (flags & kClipLevel) {
    if (!(std::isfinite(clip) && clip > 0.0)) {
      return Status::Error("terms: clip_level: expected a positive finite level");
    }
    t.clip_level = clip;
  }
  if (count > kMaxNotes) {
    return Status::Error("terms: notes: " + std::to_string(count) + " notes, at most " +
                         std::to_string(kMaxNotes));
  }
  for (uint32_t i = 0; i < count; ++i) {
    uint32_t size = 0;
    if (!in.Get(&size) || size > kMaxNoteBytes || !in.Holds(size, 1)) {
      return Status::Error("terms: notes[" + std::to_string(i) + "]: truncated or over " +
                           std::to_string(kMaxNoteBytes) + " bytes");
    }
    std::string note(size, '\0');
    in.GetBytes(note.data(), size);
    if (!IsPrintableNote(note)) {
      return Status::Error("terms: notes[" + std::to_string(i) +
                           "]: not UTF-8, or holds a control character");
    }
    t.notes.push_back(std::move(note));
  }
  return t;
}

}  // namespace lumitree
