// Which terms a reconstruction simulates, from the effects the dataset declares
// (native/README.md, "Declared effects"), checked against the samples. A declared effect turns
// its term on and an undeclared one off; without a declaration every term a scene may need is
// on, as before the capture recorded its effects. Where the samples contradict the declaration,
// a note says so and the samples win.
#pragma once

#include <functional>

#include "appearance/model_terms.h"
#include "fit/bounds.h"
#include "io/dataset.h"
#include "lightfield/light_field.h"

namespace lumitree {

Result<ReconstructionTerms> ChooseTerms(const DatasetEffects& effects,
                                        const LightField& light_field);
// The same where the light field holds only some of the samples (a part of a partition,
// lightfield/partition.h): `samples_above_one` counts, over all of them, those a clipping sensor
// could not have recorded (a channel above kSensorCountAbove).
inline constexpr double kSensorCountAbove = 1.0 + kClipTolerance;
Result<ReconstructionTerms> ChooseTerms(const DatasetEffects& effects,
                                        const std::function<Result<uint64_t>()>& samples_above_one);

}  // namespace lumitree
