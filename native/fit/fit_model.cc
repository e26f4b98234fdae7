#include "fit/fit_model.h"

#include "appearance/model_parts.h"
#include "fit/leaf_fitter.h"
#include "lightfield/held_out_views.h"
#include "lightfield/leaf_normals.h"
#include "util/check.h"
#include "util/parallel.h"
#include "util/progress.h"

namespace lumitree {

Status FitOptions::Check() const {
  if (!IsPowerOfTwo(quadtree_edge) || quadtree_edge < 2 ||
      quadtree_edge > DirectionQuadtree::kMaxEdge) {
    return Status::Error("--quadtree-edge: expected a power of two in [2, 4096]");
  }
  if (max_iterations < 1) return Status::Error("--max-iterations: expected at least 1");
  return Status::Ok();
}

nlohmann::json FitReport::ToJson() const {
  return {{"leaves", leaves},       {"skipped_flat", skipped_flat},
          {"solves", solves},       {"bounded_solves", bounded_solves},
          {"fallbacks", fallbacks}, {"rejected_by_bic", rejected_by_bic}};
}

namespace {

// The per-leaf quadtree axes for QuadtreeAxis::kNormal (empty: the thesis's world +Z for all),
// from the caller's normals or, without them, estimated here into `estimated`.
std::span<const Eigen::Vector3f> QuadtreeAxes(const LightField& lf, const FitOptions& options,
                                              std::span<const Eigen::Vector3f> leaf_normals,
                                              std::vector<Eigen::Vector3f>* estimated) {
  if (options.quadtree_axis != QuadtreeAxis::kNormal) return {};
  if (leaf_normals.size() == lf.leaf_count()) return leaf_normals;
  // The build's neighbourhood normals are these (the default NormalOptions; the thread count
  // changes nothing), and need no samples.
  if (lf.neighbourhood_normals.normal.size() == lf.leaf_count()) {
    return lf.neighbourhood_normals.normal;
  }
  NormalOptions no;
  no.threads = options.threads;
  *estimated = EstimateLeafNormals(lf, no).normal;
  return *estimated;
}

// Everything of the model but the appearance and the background colours.
Model ModelSkeleton(const LightField& lf, const FitOptions& options) {
  Model model;
  model.background_estimator = options.background;
  model.voxel_m = lf.voxel_m;
  model.quadtree_edge = options.quadtree_edge;
  model.sample_count = lf.sample_count();
  model.position_m = lf.leaf_position_m;
  model.background_rgb.resize(lf.leaf_count());
  model.surfels = Surfels(lf.voxel_m);
  if (options.leave_out_held_out_views) return model;
  model.surfels.Reserve(lf.leaf_surface.size());
  for (const LeafSurface& surface : lf.leaf_surface) model.surfels.Add(surface);
  return model;
}

// The leaf's samples, or, with leave_out_held_out_views, those of the other views (in `kept`).
std::span<const LightFieldSample> SamplesToFit(const LightField& lf, const FitOptions& options,
                                               size_t leaf, std::vector<LightFieldSample>* kept) {
  const std::span<const LightFieldSample> samples = lf.SamplesOf(leaf);
  if (!options.leave_out_held_out_views) return samples;
  kept->clear();
  for (const LightFieldSample& s : samples) {
    if (!IsHeldOutView(s.view())) kept->push_back(s);
  }
  return *kept;
}

// Leaves [begin, end) of one worker.
void FitLeafRange(const LightField& lf, const FitOptions& options,
                  std::span<const Eigen::Vector3f> axis, size_t begin, size_t end,
                  LeafFitter& fitter, Progress* progress, std::vector<uint32_t>* element_count,
                  Model* model) {
  std::vector<LightFieldSample> kept;
  for (size_t i = begin; i < end; ++i) {
    const DirectionFrame frame =
        axis.empty() ? DirectionFrame() : DirectionFrame::AboutAxis(axis[i].cast<double>());
    DirectionQuadtree q =
        DirectionQuadtree::Build(SamplesToFit(lf, options, i, &kept), frame, options.quadtree_edge);
    (*element_count)[i] = static_cast<uint32_t>(q.elements().size());
    const LeafObservations obs = MakeObservations(q, frame, options.background, options.clip_level);
    model->background_rgb[i] = fitter.FitLeaf(i, std::move(q), obs).cast<float>();
    if ((i - begin) % 1024 == 0) progress->Advance(std::min<size_t>(1024, end - i));
  }
}

// Builds each leaf's quadtree and observations and fits it, in parallel over leaves (a range of
// leaves whose samples are in memory at a time); returns each leaf's number of quadtree
// elements, which size the raw model of the same light field.
Result<std::vector<uint32_t>> FitLeaves(const LightField& lf, const FitOptions& options,
                                        std::span<const Eigen::Vector3f> axis, LeafFitter& fitter,
                                        Model* model) {
  const size_t leaves = lf.leaf_count();
  std::vector<uint32_t> element_count(leaves);
  Progress progress("reconstruct: fitting leaves", leaves, options.progress);
  const auto fit_range = [&](size_t range_begin, size_t range_end) {
    ParallelChunks(range_end - range_begin, kLeavesPerChunk, options.threads,
                   [&](size_t b, size_t e, int) {
                     FitLeafRange(lf, options, axis, range_begin + b, range_begin + e, fitter,
                                  &progress, &element_count, model);
                   });
  };
  if (Status s = lf.ForEachLeafRange(fit_range); !s.ok()) return s;
  return element_count;
}

void Report(size_t leaves, const FitCounters& counters, FitReport* report) {
  if (!report) return;
  report->leaves = leaves;
  report->skipped_flat = counters.skipped_flat;
  report->solves = counters.solves;
  report->bounded_solves = counters.bounded_solves;
  report->fallbacks = counters.fallbacks;
  report->rejected_by_bic = counters.rejected_by_bic;
}

}  // namespace

Result<Model> FitModel(const LightField& lf, const FitOptions& options,
                       LeafFitterFactory make_fitter, FitReport* report,
                       std::span<const Eigen::Vector3f> leaf_normals) {
  if (Status s = options.Check(); !s.ok()) return s;
  const size_t leaves = lf.leaf_count();
  std::vector<Eigen::Vector3f> estimated;
  const auto axis = QuadtreeAxes(lf, options, leaf_normals, &estimated);
  Model model = ModelSkeleton(lf, options);
  FitCounters counters;
  std::unique_ptr<LeafFitter> fitter = make_fitter(options, leaves, &counters);
  const auto elements = FitLeaves(lf, options, axis, *fitter, &model);
  if (!elements.ok()) return elements.status();
  // The raw model of the same light field, before any colour term (fit/colour_term.h).
  uint64_t total_elements = 0;
  for (uint32_t c : elements.value()) total_elements += c;
  model.raw_bytes = RawModelBytes(model.terms, leaves, total_elements);
  model.appearance = fitter->Assemble();
  LUMITREE_CHECK(model.appearance != nullptr);
  model.method = model.appearance->method();
  Report(leaves, counters, report);
  if (report) report->quadtree_elements = std::move(elements.value());
  return model;
}

}  // namespace lumitree
