// The views every fit that must earn its terms holds out (native/README.md, "Stages"): every
// kHeldOutEvery-th train view, view % kHeldOutEvery == kHeldOutEvery - 1. The material fit and
// the light refinement do not see them, so that a light or its refinement is judged on samples
// that did not shape it (scene/light_worth.h); a leaf's colour term likewise
// (fit/colour_term.h).
#pragma once

#include <cstdint>

namespace lumitree {

inline constexpr uint32_t kHeldOutEvery = 8;
inline bool IsHeldOutView(uint32_t view) { return view % kHeldOutEvery == kHeldOutEvery - 1; }

}  // namespace lumitree
