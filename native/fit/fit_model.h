// Stage 5 of reconstruction (README.md, "Methods"): the appearance model of every leaf, fitted from
// its direction quadtree, in parallel over leaves (output identical for any thread count).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>

#include "appearance/model.h"
#include "fit/phong_fit.h"
#include "lightfield/light_field.h"

namespace lumitree {

// The axis of each leaf's direction quadtree: the thesis's fixed world +Z, or the leaf's estimated
// surface normal (lightfield/leaf_normals.h), which puts the visible hemisphere in the inner half
// of the disk, where the azimuthal-equidistant map distorts least. Methods that store disk
// coordinates in one frame for all leaves (raw, intuitive) take only +Z; the method registry
// (methods/registry.h) says which.
enum class QuadtreeAxis { kWorldZ, kNormal };

struct FitOptions {
  Method method = Method::kAuto;  // what reconstruct runs (methods/registry.h); FitModel's
                                  // model takes the id of its fitter's appearance
  BackgroundEstimator background = BackgroundEstimator::kMedianMad;
  int quadtree_edge = 64;  // direction quadtree edge lq, in elements (a power of two)
  QuadtreeAxis quadtree_axis = QuadtreeAxis::kWorldZ;
  int max_iterations = 50;  // Ceres iterations per lobe solve (phong, auto)
  int threads = 0;
  bool progress = true;
  // The sensor's clip level when the dataset declares one (fit/terms.h); unset: recognised from
  // plateaus.
  std::optional<double> clip_level;
  // Leaves the held-out views' samples (lightfield/held_out_views.h) out of every leaf's fit, so
  // that those views can judge it (scene/lobe_choice.h). Such a model is judged, not rendered:
  // it carries no surfels, which would weigh more than its lobes.
  bool leave_out_held_out_views = false;

  Status Check() const;
};

struct FitReport {
  uint64_t leaves = 0;
  uint64_t skipped_flat = 0;     // auto/phong: leaves with nothing above the noise, not fitted
  uint64_t solves = 0;           // lobe solves (TinySolver)
  uint64_t bounded_solves = 0;   // of those, finished by the bounded ceres::Solve
  uint64_t fallbacks = 0;        // solves that failed and were retried with fewer lobes
  uint64_t rejected_by_bic = 0;  // auto: lobes fitted and then dropped by the criterion
  // Per leaf, its direction quadtree's elements (what a partitioned reconstruction's parts
  // size the raw model by); not in ToJson.
  std::vector<uint32_t> quadtree_elements;
  nlohmann::json ToJson() const;
};

// Makes a method's fitter for `leaves` leaves (fit/leaf_fitter.h).
class LeafFitter;
using LeafFitterFactory = std::unique_ptr<LeafFitter> (*)(const FitOptions& options, size_t leaves,
                                                          FitCounters* counters);

// The per-point model of the fitter `make_fitter` makes (fit/leaf_fitter.h). `leaf_normals`: the
// leaves' normals when the caller has them already (scene/global_fit.h does); with
// QuadtreeAxis::kNormal and none given, FitModel estimates them itself.
Result<Model> FitModel(const LightField& light_field, const FitOptions& options,
                       LeafFitterFactory make_fitter, FitReport* report = nullptr,
                       std::span<const Eigen::Vector3f> leaf_normals = {});

}  // namespace lumitree
