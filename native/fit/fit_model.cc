#include "fit/fit_model.h"

#include "appearance/diffuse_appearance.h"
#include "appearance/global_appearance.h"
#include "appearance/intuitive_appearance.h"
#include "appearance/lobe_appearance.h"
#include "appearance/raw_appearance.h"
#include "appearance/sh_appearance.h"
#include "appearance/sh_basis.h"
#include "fit/intuitive_fit.h"
#include "fit/sh_fit.h"
#include "lightfield/leaf_normals.h"
#include "util/parallel.h"
#include "util/progress.h"

namespace lumitree {

Status FitOptions::Check() const {
  if (!IsPowerOfTwo(quadtree_edge) || quadtree_edge < 2 ||
      quadtree_edge > DirectionQuadtree::kMaxEdge) {
    return Status::Error("--quadtree-edge: expected a power of two in [2, 4096]");
  }
  if (max_iterations < 1) return Status::Error("--max-iterations: expected at least 1");
  if (quadtree_axis == QuadtreeAxis::kNormal &&
      (method == Method::kRaw || method == Method::kIntuitive)) {
    return Status::Error(
        "--quadtree-axis normal: not for --method raw or intuitive (they store "
        "disk coordinates in the one +Z frame)");
  }
  return Status::Ok();
}

nlohmann::json FitReport::ToJson() const {
  return {{"leaves", leaves},       {"skipped_flat", skipped_flat},
          {"solves", solves},       {"bounded_solves", bounded_solves},
          {"fallbacks", fallbacks}, {"rejected_by_bic", rejected_by_bic}};
}

Result<Model> FitModel(const LightField& lf, const FitOptions& options, FitReport* report,
                       std::span<const Eigen::Vector3f> leaf_normals) {
  if (Status s = options.Check(); !s.ok()) return s;
  if (options.method == Method::kGlobal) {
    return Status::Error("--method global is fitted by FitGlobalModel (scene/global_fit.h)");
  }
  const size_t leaves = lf.leaf_count();
  const DirectionFrame frame;             // the thesis's axis, world +Z
  std::span<const Eigen::Vector3f> axis;  // per leaf, with QuadtreeAxis::kNormal
  std::vector<Eigen::Vector3f> estimated;
  if (options.quadtree_axis == QuadtreeAxis::kNormal) {
    if (leaf_normals.size() == leaves) {
      axis = leaf_normals;
    } else {
      NormalOptions no;
      no.threads = options.threads;
      estimated = EstimateLeafNormals(lf, no).normal;
      axis = estimated;
    }
  }
  const Method method = options.method;
  Model model;
  model.method = method;
  model.background_estimator = options.background;
  model.voxel_m = lf.voxel_m;
  model.quadtree_edge = options.quadtree_edge;
  model.sample_count = lf.samples.size();
  model.position_m = lf.leaf_position_m;
  model.background_rgb.resize(leaves);
  model.surfels = Surfels(lf.voxel_m);
  for (const LeafSurface& surface : lf.leaf_surface) model.surfels.Add(surface);

  // Per-leaf results in slots, filled in parallel, then assembled in leaf order.
  std::vector<DirectionQuadtree> quadtrees(method == Method::kRaw ? leaves : 0);
  std::vector<std::vector<PhongLobe>> lobes(
      method == Method::kPhong || method == Method::kAuto ? leaves : 0);
  std::vector<std::optional<IntuitiveHighlight>> highlights(method == Method::kIntuitive ? leaves
                                                                                         : 0);
  const int sh_degree = method == Method::kSh2 ? 2 : 3;
  const bool sh = method == Method::kSh2 || method == Method::kSh3;
  std::vector<float> sh_coefficients(sh ? leaves * 3 * ShCoefficients(sh_degree) : 0);
  std::vector<uint32_t> element_count(leaves);
  FitCounters counters;
  PhongFitOptions phong;
  phong.select_by_bic = method == Method::kAuto;
  phong.max_iterations = options.max_iterations;
  {
    Progress progress("reconstruct: fitting leaves", leaves, options.progress);
    ParallelRanges(leaves, options.threads, [&](size_t begin, size_t end, int) {
      for (size_t i = begin; i < end; ++i) {
        const DirectionFrame leaf_frame =
            axis.empty() ? frame : DirectionFrame::AboutAxis(axis[i].cast<double>());
        DirectionQuadtree q =
            DirectionQuadtree::Build(lf.SamplesOf(i), leaf_frame, options.quadtree_edge);
        element_count[i] = static_cast<uint32_t>(q.elements().size());
        const LeafObservations obs = MakeObservations(q, leaf_frame, options.background);
        Eigen::Vector3d background = obs.background;
        switch (method) {
          case Method::kRaw:
            quadtrees[i] = std::move(q);
            break;
          case Method::kPhong:
          case Method::kAuto: {
            PhongFitResult r = FitPhongLeaf(obs, phong, &counters);
            background = r.background;
            lobes[i] = std::move(r.lobes);
            break;
          }
          case Method::kIntuitive:
            highlights[i] = FitIntuitiveLeaf(obs);
            break;
          case Method::kSh2:
          case Method::kSh3: {
            const auto c = FitShLeaf(obs, sh_degree);
            std::copy(c.begin(), c.end(), sh_coefficients.begin() + i * c.size());
            break;
          }
          default:
            break;
        }
        model.background_rgb[i] = background.cast<float>();
        if ((i - begin) % 1024 == 0) progress.Advance(std::min<size_t>(1024, end - i));
      }
    });
  }
  uint64_t elements = 0;
  for (uint32_t c : element_count) elements += c;
  // The raw model of the same light field, before any colour term (fit/colour_term.h).
  model.raw_bytes = kModelFixedBytes + leaves * kCommonBytesPerLeaf + model.surfels.PayloadBytes() +
                    RawAppearance::PayloadBytesFor(leaves, elements);
  switch (method) {
    case Method::kRaw: {
      auto raw = std::make_unique<RawAppearance>(options.quadtree_edge, frame);
      for (const auto& q : quadtrees) raw->AddLeaf(q);
      model.appearance = std::move(raw);
      break;
    }
    case Method::kPhong: {
      auto a = std::make_unique<LobeAppearance>(method);
      for (const auto& l : lobes) a->AddLeaf(l);
      model.appearance = std::move(a);
      break;
    }
    case Method::kAuto: {
      // Per-point lobes only, in the global container (no lights, no per-leaf global data);
      // scene/global_fit.h adds lights and materials when it finds them.
      auto a = std::make_unique<GlobalAppearance>(method, std::vector<SceneLight>{},
                                                  std::vector<SceneMaterial>{}, true);
      for (const auto& l : lobes)
        a->AddLeaf(Eigen::Vector3f::UnitZ(), GlobalAppearance::kNoMaterial, 0, l);
      model.appearance = std::move(a);
      break;
    }
    case Method::kIntuitive: {
      auto a = std::make_unique<IntuitiveAppearance>();
      for (const auto& h : highlights) a->AddLeaf(h);
      model.appearance = std::move(a);
      break;
    }
    case Method::kSh2:
    case Method::kSh3: {
      auto a = std::make_unique<ShAppearance>(sh_degree);
      const size_t per = 3 * ShCoefficients(sh_degree);
      for (size_t i = 0; i < leaves; ++i) a->AddLeaf(sh_coefficients.data() + i * per);
      model.appearance = std::move(a);
      break;
    }
    default:
      model.appearance = std::make_unique<DiffuseAppearance>();
      break;
  }
  if (report) {
    report->leaves = leaves;
    report->skipped_flat = counters.skipped_flat;
    report->solves = counters.solves;
    report->bounded_solves = counters.bounded_solves;
    report->fallbacks = counters.fallbacks;
    report->rejected_by_bic = counters.rejected_by_bic;
  }
  return model;
}

}  // namespace lumitree
