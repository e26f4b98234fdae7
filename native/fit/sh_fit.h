// Per-leaf least-squares spherical harmonics (the peer model, appearance/sh_appearance.h):
// minimise sum_i w_i |sum_k c_k Y_k(d_i) - I_i|^2 + lambda |c_{k>0}|^2 per channel. A ring sees a
// leaf from a band of directions only, so the system is rank-deficient without the ridge term;
// lambda = kShRidge times the mean diagonal of the normal matrix keeps unseen directions near the
// mean colour instead of ringing (the DC term is not penalised).
#pragma once

#include <vector>

#include "fit/observations.h"

namespace lumitree {

inline constexpr double kShRidge = 1e-2;

// ShCoefficients(degree) x 3 floats, coefficient-major.
std::vector<float> FitShLeaf(const LeafObservations& leaf, int degree);

}  // namespace lumitree
