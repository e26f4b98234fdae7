// Colour detail below a leaf (native/README.md, "Geometry"): a linear colour term across the
// leaf's surfel, fitted to what the method's own model leaves unexplained in the leaf's samples,
// and kept only where the Bayesian information criterion says the samples call for it. A
// texture or shadow edge that crosses a leaf then stays an edge instead of the leaf's average.
// Every method gets it the same way, after its own fit. With the slope comes an offset at the
// leaf's position, added to the background where the method adds the background to its own terms
// (Appearance::AddsBackground): the robust background of a leaf an edge crosses off its centre is
// the larger side's colour, and a slope through it alone puts the edge a third of a voxel off.
#pragma once

#include <Eigen/Core>
#include <span>

#include "appearance/model.h"
#include "lightfield/light_field.h"

namespace lumitree {

struct ColourTermOptions {
  bool enabled = true;
  int reweightings = 3;  // iteratively reweighted least squares passes (Huber weights)
  // Huber threshold in robust standard deviations of the residuals (the usual 95% efficiency).
  double huber_k = 1.345;
  // Residuals past this many robust standard deviations get no weight: they are highlights the
  // method left unexplained (diffuse keeps every one), not colour across the surfel.
  double reject_k = 3.0;
  // The robust scale never falls below this radiance: Cycles noise at a few samples per pixel
  // is well above it, and an exact fit must not divide by zero.
  double min_sigma = 1e-4;
  int threads = 0;
};

struct ColourTermFit {
  Eigen::Matrix<float, 3, 2> rgb_per_m = Eigen::Matrix<float, 3, 2>::Zero();
  Eigen::Vector3f offset_rgb = Eigen::Vector3f::Zero();  // at the leaf's position
  bool selected = false;
};

// One leaf. `residual_rgb[s]` is sample s's colour minus the model's prediction at the leaf's
// position; `uv_m[s]` where on the surfel it was seen. Points along a line fix the term along
// that line only (the pseudo-inverse of the rank-deficient normal equations). `with_offset`
// fits the offset too; without it the offset stays zero.
ColourTermFit FitColourTerm(std::span<const Eigen::Vector3f> residual_rgb,
                            std::span<const Eigen::Vector2f> uv_m, double voxel_m,
                            const ColourTermOptions& options, bool with_offset = true);

// Every leaf of the fitted model, in parallel; identical for any thread count. Each term is
// fitted to the samples of the views that are not held out (lightfield/held_out_views.h), and
// kept only if the held-out views' samples agree with it: a residual that is view-dependent
// (a highlight the method left, a diffuse surface's brightening towards grazing angles) fits
// a spatial term on one set of views and not on the others. Returns the number of leaves that
// got a term, or the failure to read a bucket of samples.
Result<size_t> FitColourTerms(const LightField& light_field, const ColourTermOptions& options,
                              Model* model);

}  // namespace lumitree
