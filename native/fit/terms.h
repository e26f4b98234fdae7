// Which terms a reconstruction simulates, from the effects the dataset declares
// (native/README.md, "Declared effects"), checked against the samples. A declared effect turns
// its term on and an undeclared one off; without a declaration every term a scene may need is
// on, as before the capture recorded its effects. Where the samples contradict the declaration,
// a note says so and the samples win.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "lightfield/light_field.h"

namespace lumitree {

struct ReconstructionTerms {
  bool declared = false;  // the dataset declares its effects
  // Shadow rays towards each light (scene/visibility.h); off when `shadows` is not declared, so
  // that every light in front of a surface lights it.
  bool shadow_rays = true;
  // The sensor's clip level (linear, sensor_8bit: 1): an observation at it bounds the model from
  // below (the thesis's virtual colours). Unset: clipping is recognised from plateaus instead
  // (fit/observations.h).
  std::optional<double> clip_level;
  std::vector<std::string> notes;  // one line each: what was decided and why

  nlohmann::json ToJson() const;
};

Result<ReconstructionTerms> ChooseTerms(const DatasetEffects& effects,
                                        const LightField& light_field);

}  // namespace lumitree
