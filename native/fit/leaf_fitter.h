// One fitter per per-point method (README.md, "Methods"): FitModel builds every leaf's direction
// quadtree and observations, hands them to the method's fitter in parallel (each leaf into its
// own slot), then asks the fitter for the appearance, assembled in leaf order. The method
// registry (methods/registry.h) names each method's factory; a new method brings its own fitter
// and needs no branch in FitModel.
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

// The built-in per-point methods' fitters (each a LeafFitterFactory, fit/fit_model.h). Lobe
// solves are counted into `counters`, which must outlive the fitter.
std::unique_ptr<LeafFitter> MakeRawFitter(const FitOptions& options, size_t leaves, FitCounters*);
std::unique_ptr<LeafFitter> MakeDiffuseFitter(const FitOptions&, size_t, FitCounters*);
// phong (the thesis, §3.3): every lobe the detection finds and the solve keeps.
std::unique_ptr<LeafFitter> MakePhongFitter(const FitOptions& options, size_t leaves,
                                            FitCounters* counters);
// auto: the lobes the information criterion keeps, in the global container without lights.
std::unique_ptr<LeafFitter> MakeAutoFitter(const FitOptions& options, size_t leaves,
                                           FitCounters* counters);
std::unique_ptr<LeafFitter> MakeIntuitiveFitter(const FitOptions&, size_t leaves, FitCounters*);
std::unique_ptr<LeafFitter> MakeSh2Fitter(const FitOptions&, size_t leaves, FitCounters*);
std::unique_ptr<LeafFitter> MakeSh3Fitter(const FitOptions&, size_t leaves, FitCounters*);

}  // namespace lumitree
