// Per-leaf highlight detection and fitting: the thesis's Phong method (§3.3) and lumitree's `auto`.
//
//  1. observations and background (fit/observations.h);
//  2. neighbour graph, peaks, groups by falling gradients (fit/highlight_graph.h), keeping groups
//     with at least two members more than kPeakSigmas noise levels above the background;
//  3. per group, the parabolic estimate of the virtual centre and unclipped colour (3.3.2; see
//     EstimateLobe);
//  4. all lobes and the background refined together by nonlinear least squares (3.3.3;
//     fit/phong_cost.h): Ceres' TinySolver with a Huber loss by IRLS, and where a bound is hit
//     the bounded ceres::Solve from there; a failed or non-finite solve drops the weakest lobe
//     and tries again (counted as a fallback), down to no lobe.
//  5. `auto` only: the model the samples call for, by the Bayesian information criterion over
//     the 3-channel residuals: BIC(K) = m ln(SSE_K / m) + (3 + 7K) ln m, for K = 0 (background
//     only) up to the fitted lobes; and a leaf whose every observation is within kPeakSigmas of
//     the background is diffuse without any fit (the cheap skip).
#pragma once

#include <atomic>
#include <vector>

#include "appearance/phong_lobe.h"
#include "fit/observations.h"

namespace lumitree {

inline constexpr double kPeakSigmas = 5.0;
inline constexpr int kMaxFittedLobes = 2;

struct PhongFitOptions {
  bool select_by_bic = false;  // auto
  int max_iterations = 50;     // Ceres LM iterations per solve
  int max_lobes = kMaxFittedLobes;
};

struct FitCounters {
  std::atomic<uint64_t> leaves{0};
  std::atomic<uint64_t> skipped_flat{0};  // no observation off the background: no fit at all
  std::atomic<uint64_t> solves{0};
  std::atomic<uint64_t> bounded_solves{0};   // TinySolver hit a bound; finished by ceres::Solve
  std::atomic<uint64_t> fallbacks{0};        // a solve failed; fewer lobes were tried
  std::atomic<uint64_t> rejected_by_bic{0};  // lobes fitted but not worth their parameters
};

struct PhongFitResult {
  Eigen::Vector3d background;
  std::vector<PhongLobe> lobes;  // brightest first
};

// The initial lobe for one peak group (the thesis, §3.3.2). The thesis fits a parabola to the
// brightness next to a saturated plateau to find the virtual centre and unclipped colour. We do the
// same in the log domain, where the Phong lobe is a paraboloid in the angle from its centre: ln(I -
// bg) = ln c + n ln cos(theta) ~ ln c - n theta^2 / 2. A weighted linear least-squares fit of an
// isotropic paraboloid to the non-clipped group members, in angle coordinates about the brightest
// member, gives at once the centre (which may lie outside the observed directions), the unclipped
// peak colour and a first exponent. With fewer than 4 usable points or a rank-deficient or
// non-concave fit, it falls back to the brightest member and a neighbour-based exponent.
PhongLobe EstimateLobe(const LeafObservations& leaf, const std::vector<int>& members);

PhongFitResult FitPhongLeaf(const LeafObservations& leaf, const PhongFitOptions& options,
                            FitCounters* counters);

// Sum of squared weighted residuals of a model over the observations (clipped ones one-sided).
double WeightedSse(const LeafObservations& leaf, const Eigen::Vector3d& background,
                   const std::vector<PhongLobe>& lobes);

}  // namespace lumitree
