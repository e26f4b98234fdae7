// The thesis's intuitive method (§3.2): one highlight per leaf, from the brightest quadtree
// elements.
#pragma once

#include <optional>

#include "appearance/intuitive_appearance.h"
#include "fit/observations.h"

namespace lumitree {

// The background (§3.2.1) comes with the observations. Then:
//  * peak by the thesis's brightness (eq. 3.5); no highlight unless it rises kPeakSigmas noise
//  levels
//    above the background (fit/phong_fit.h);
//  * peak group: the elements as bright as the peak, within one noise level (§3.2.2);
//  * centre: their mean disk position; colour: their mean colour minus the background;
//  * plateau radius (3.7, 3.8): (dx + dy) / 4 over the group;
//  * highlight radius: distance from the centre to the nearest element at the background (within
//    2 noise levels); at least one element beyond the plateau.
std::optional<IntuitiveHighlight> FitIntuitiveLeaf(const LeafObservations& leaf);

}  // namespace lumitree
