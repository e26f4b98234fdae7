// Which terms a reconstruction simulates, from the effects the dataset declares
// (native/README.md, "Declared effects"), checked against the samples. A declared effect turns
// its term on and an undeclared one off; without a declaration every term a scene may need is
// on, as before the capture recorded its effects. Where the samples contradict the declaration,
// a note says so and the samples win.
#pragma once

#include "appearance/model_terms.h"
#include "io/dataset.h"
#include "lightfield/light_field.h"

namespace lumitree {

Result<ReconstructionTerms> ChooseTerms(const DatasetEffects& effects,
                                        const LightField& light_field);

}  // namespace lumitree
