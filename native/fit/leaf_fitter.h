// One fitter per method (README.md, "Methods"): FitModel builds every leaf's direction quadtree
// and observations, hands them to the method's fitter in parallel (each leaf into its own slot),
// then asks the fitter for the appearance, assembled in leaf order. Adding a method means a
// fitter here and its appearance, not another branch in FitModel.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "appearance/appearance.h"
#include "fit/fit_model.h"
#include "fit/observations.h"
#include "fit/phong_fit.h"
#include "lightfield/direction_quadtree.h"

namespace lumitree {

class LeafFitter {
 public:
  virtual ~LeafFitter() = default;
  // Fits leaf `leaf`; called once per leaf, from any thread. Returns the leaf's background colour
  // (linear RGB), which a fitter may refine from the observations' estimate.
  virtual Eigen::Vector3d FitLeaf(size_t leaf, DirectionQuadtree&& quadtree,
                                  const LeafObservations& observations) = 0;
  // The appearance of every leaf, after all FitLeaf calls.
  virtual std::unique_ptr<Appearance> Assemble() = 0;
};

// The fitter for options.method (not global, which scene/global_fit.h fits), for `leaves`
// leaves. Lobe solves are counted into `counters`, which must outlive the fitter.
std::unique_ptr<LeafFitter> MakeLeafFitter(const FitOptions& options, size_t leaves,
                                           FitCounters* counters);

}  // namespace lumitree
