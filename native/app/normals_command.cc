// `lumitree normals`: the leaf normals (lightfield/leaf_normals.h) checked against the dataset's
// Normal pass. Each leaf's true normal is the mean of the Normal pass over the train pixels that
// land in it; a leaf whose true normals spread by more than kEdgeSpreadDeg is an edge leaf (it
// straddles a crease or a silhouette), reported apart from the smooth ones. Smooth leaves are
// split again into flat and curved ones (a face neighbour's true normal differs by more than
// kCurvedDeg), so that a large plane (a floor) does not hide the error on curved surfaces.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "io/exr_view.h"
#include "lightfield/leaf_normals.h"
#include "lightfield/light_field.h"
#include "util/atomic_file.h"
#include "util/output_guard.h"
#include "util/progress.h"

namespace lumitree {
namespace {

constexpr double kEdgeSpreadDeg = 5.0;
constexpr double kCurvedDeg = 0.5;

nlohmann::json Stats(std::vector<double> deg) {
  if (deg.empty()) return {{"leaves", 0}};
  std::sort(deg.begin(), deg.end());
  auto q = [&](double f) { return deg[static_cast<size_t>(f * (deg.size() - 1))]; };
  return {{"leaves", deg.size()}, {"median_deg", q(0.5)}, {"p90_deg", q(0.9)}, {"max_deg", q(1.0)}};
}

}  // namespace

namespace {

// Per leaf, the sum and count of the Normal pass's unit normals over the train views' pixels
// that land in it.
struct TruthNormals {
  std::vector<Eigen::Vector3d> sum;
  std::vector<uint32_t> count;
};

Result<TruthNormals> GatherTruthNormals(const Dataset& ds, const LightField& lf) {
  TruthNormals truth{std::vector<Eigen::Vector3d>(lf.leaf_count(), Eigen::Vector3d::Zero()),
                     std::vector<uint32_t>(lf.leaf_count(), 0)};
  const auto train = ds.Split("train");
  Progress progress("normals: Normal pass", train.size(), true);
  for (const DatasetFrame* f : train) {
    ViewReadOptions ro;
    ro.need_normal = true;
    auto view = ReadViewExr(ds.PathOf(*f), ro, f->camera.width_px, f->camera.height_px);
    if (!view.ok()) return view.status();
    for (int j = 0; j < view->height; ++j) {
      for (int i = 0; i < view->width; ++i) {
        const size_t p = static_cast<size_t>(j) * view->width + i;
        if (!IsSurfacePixel(view->alpha[p], view->depth_m[p], ds)) continue;
        auto leaf = lf.octree.FindLeaf(f->camera.UnprojectPixel(i, j, view->depth_m[p]));
        if (!leaf) continue;
        const Eigen::Vector3d n(view->normal[3 * p], view->normal[3 * p + 1],
                                view->normal[3 * p + 2]);
        if (n.norm() < 0.5) continue;  // no normal written at this pixel
        truth.sum[*leaf] += n.normalized();
        ++truth.count[*leaf];
      }
    }
    progress.Advance();
  }
  return truth;
}

// The angle between estimate and truth per leaf, in degrees, sorted into the classes of the
// report: edges (the truth's normals disagree within the leaf), and smooth leaves, flat or curved
// (a face neighbour's truth turns by more than kCurvedDeg).
struct AngleClasses {
  std::vector<double> smooth, flat, curved, edge, all;
};

AngleClasses ClassifyAngles(const LightField& lf, const LeafNormals& est, const TruthNormals& t) {
  AngleClasses a;
  const double edge_cos = std::cos(kEdgeSpreadDeg * M_PI / 180.0);
  const double curved_cos = std::cos(kCurvedDeg * M_PI / 180.0);
  for (size_t l = 0; l < lf.leaf_count(); ++l) {
    if (t.count[l] == 0) continue;
    const double resultant = t.sum[l].norm() / t.count[l];  // 1: every normal agrees
    const Eigen::Vector3d truth = t.sum[l].normalized();
    const double c = std::clamp(truth.dot(est.normal[l].cast<double>()), -1.0, 1.0);
    const double deg = std::acos(c) * 180.0 / M_PI;
    a.all.push_back(deg);
    if (resultant < edge_cos) {
      a.edge.push_back(deg);
      continue;
    }
    a.smooth.push_back(deg);
    bool is_curved = false;
    lf.octree.ForEachNeighbour(l, 1, [&](size_t j, const Eigen::Vector3i& offset) {
      const bool face = offset.cwiseAbs().sum() == 1;
      if (face && t.count[j] > 0 && t.sum[j].normalized().dot(truth) < curved_cos) is_curved = true;
    });
    (is_curved ? a.curved : a.flat).push_back(deg);
  }
  return a;
}

}  // namespace

Status RunNormals(const NormalsOptions& o) {
  auto ds = LoadDataset(o.dataset);
  if (!ds.ok()) return ds.status();
  if (!o.json.empty()) {
    if (Status s = CheckNotAnInput(o.json, ds->Files(), "--json"); !s.ok()) return s;
  }
  LightFieldOptions lfo;
  lfo.threads = o.threads;
  auto lf = BuildLightField(ds.value(), lfo);
  if (!lf.ok()) return lf.status();
  NormalOptions no;
  no.threads = o.threads;
  no.radius_cells = o.radius_cells;
  const LeafNormals est = EstimateLeafNormals(lf.value(), no);
  auto truth = GatherTruthNormals(ds.value(), lf.value());
  if (!truth.ok()) return truth.status();
  const AngleClasses a = ClassifyAngles(lf.value(), est, truth.value());
  nlohmann::json out = {{"leaves", lf->leaf_count()},
                        {"fallbacks", est.fallbacks},
                        {"radius_cells", no.radius_cells},
                        {"edge_spread_deg", kEdgeSpreadDeg},
                        {"all", Stats(a.all)},
                        {"curved_deg", kCurvedDeg},
                        {"smooth", Stats(a.smooth)},
                        {"smooth_flat", Stats(a.flat)},
                        {"smooth_curved", Stats(a.curved)},
                        {"edge", Stats(a.edge)}};
  std::printf("%s\n", out.dump(2).c_str());
  if (!o.json.empty()) return WriteFileAtomically(o.json, out.dump(2) + "\n");
  return Status::Ok();
}

}  // namespace lumitree
