// Which terms a reconstruction simulated, and why (native/README.md, "Declared effects"): chosen
// from the dataset's declared effects and the samples (fit/terms.h), and stored in the model so
// that `lumitree info` reports them. The record's bytes are in appearance/model_file.h.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "util/bytes.h"
#include "util/status.h"

namespace lumitree {

struct ReconstructionTerms {
  // Bounds on the stored notes, so that a hostile file cannot make the reader allocate much.
  static constexpr uint32_t kMaxNotes = 64;
  static constexpr uint32_t kMaxNoteBytes = 4096;

  bool declared = false;  // the dataset declares its effects
  // Shadow rays towards each light (scene/visibility.h); off when `shadows` is not declared, so
  // that every light in front of a surface lights it.
  bool shadow_rays = true;
  // The sensor's clip level (linear, sensor_8bit: 1): an observation at it bounds the model from
  // below (the thesis's virtual colours). Unset: clipping is recognised from plateaus instead
  // (fit/observations.h).
  std::optional<double> clip_level;
  // A reflected-environment term for each glossy material (scene/environment_fit.h): on when
  // environment_light or glossy_interreflection is declared, or nothing is.
  bool environment = true;
  // One line each, in UTF-8 without control characters: what was decided and why.
  std::vector<std::string> notes;

  // What a note may hold: UTF-8 without control characters, so `info` prints it on one line.
  static bool IsPrintableNote(const std::string& note);

  nlohmann::json ToJson() const;
  void Serialize(ByteWriter& out) const;
  size_t PayloadBytes() const;
  // Fails on truncation, unknown flags, a clip level that is not a positive finite number, or
  // notes past the bounds above, not UTF-8 or holding control characters; the message names the
  // field.
  static Result<ReconstructionTerms> Deserialize(ByteReader& in);
};

}  // namespace lumitree
